"""WholeBodyCommand: one actuation vector from the two MPCs, with torque limits applied.

tau = [tau_leg; tau_arm] (held from the controllers' last tick) - D v_j (joint damping, zero
at rest, so it leaves the steady state untouched) + wrist PD (the wrist's angles orient the
gripper; they do not move the end effector, so the arm MPC does not command them), clipped to
the actuators' effort limits. It runs every plant step, because the gripper's small inertia
needs its PD faster than 50 Hz. Every controller period it counts whether any actuator was at
its limit.

Ports: input `state`, `leg_torque` (12), `arm_torque` (6); output `actuation` (18, N m),
`saturation_count` (1: controller ticks with an actuator at its limit).
"""


import dataclasses

import numpy as np
from pydrake.systems.framework import LeafSystem

from locosoil.models.robot import (
    ACTUATED_JOINTS,
    RobotGeometry,
    actuated_joint_indices,
    arm_joint_name,
    effort_limits,
)

WRIST = tuple(arm_joint_name(j) for j in ("wrist_roll", "wrist_pitch", "wrist_yaw"))


@dataclasses.dataclass
class WholeBodyCommandParams:
    leg_damping: float = 1.0  # N m s/rad
    arm_damping: float = 2.0  # N m s/rad, base_yaw, shoulder_pitch, elbow
    wrist_kp: float = 20.0  # N m/rad
    wrist_kd: float = 0.5  # N m s/rad
    period: float = 0.02  # s, the controllers' period (for the saturation count)


class WholeBodyCommand(LeafSystem):
    def __init__(self, plant, params: WholeBodyCommandParams = None):
        super().__init__()
        params = params or WholeBodyCommandParams()
        self._qi, self._vi = actuated_joint_indices(plant)
        self._nq = plant.num_positions()
        n = len(ACTUATED_JOINTS)
        self._limit = effort_limits(plant)
        d = np.full(n, params.leg_damping)
        d[12:] = params.arm_damping
        self._wrist = np.array([ACTUATED_JOINTS.index(j) for j in WRIST])
        d[self._wrist] = params.wrist_kd
        self._damping = d
        self._wrist_kp = params.wrist_kp
        stand = RobotGeometry().standing_positions()
        self._wrist_q = np.array([stand[j] for j in WRIST])
        self._state_port = self.DeclareVectorInputPort("state", plant.num_positions() + plant.num_velocities())
        self._leg_port = self.DeclareVectorInputPort("leg_torque", 12)
        self._arm_port = self.DeclareVectorInputPort("arm_torque", 6)
        self.DeclareVectorOutputPort("actuation", n, self._CalcActuation)
        self._count = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(params.period, 0.0, self._Count)
        self.DeclareInitializationDiscreteUpdateEvent(
            lambda context, discrete_state: discrete_state.get_mutable_vector(self._count).SetAtIndex(0, 0.0))
        self.DeclareVectorOutputPort(
            "saturation_count", 1, lambda c, o: o.SetFromVector(c.get_discrete_state(self._count).get_value()),
            {self.xd_ticket()},
        )

    def _Raw(self, context):
        x = self._state_port.Eval(context)
        v = x[self._nq + self._vi]
        tau = np.concatenate([self._leg_port.Eval(context), self._arm_port.Eval(context)])
        tau = tau - self._damping * v
        tau[self._wrist] += self._wrist_kp * (self._wrist_q - x[self._qi[self._wrist]])
        return tau

    def _CalcActuation(self, context, output):
        output.SetFromVector(np.clip(self._Raw(context), -self._limit, self._limit))

    def _Count(self, context, discrete_state):
        at_limit = np.any(np.abs(self._Raw(context)) >= self._limit)
        c = context.get_discrete_state(self._count).get_value()[0]
        discrete_state.get_mutable_vector(self._count).SetAtIndex(0, c + float(at_limit))
