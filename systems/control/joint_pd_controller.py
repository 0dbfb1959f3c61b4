"""JointPdController: the baseline a user tries first; joint-space PD plus a static feedforward.

tau = tau_ff + Kp (q_d - q) - Kd v_j, per actuated joint, clipped to the effort limits. The
feedforward tau_ff holds the robot's weight on its feet at the pose it is computed for: it solves
the static balance of eq. 2 with zero velocity and acceleration,
    0 = tau_g(q) + S^T tau + J_c(q)^T F_c,
for the joint torques tau and the foot forces F_c of least norm (`StaticBalance`); with it the
PD's error at the pose is zero up to the soil's sinkage. The desired joint positions come from
the input port `desired_joint_positions` (one per actuator, in actuation order: the paper robot's
18 in ACTUATED_JOINTS order), so a caller can also move the arm with it.

Ports: input `state` ([q; v] of the plant), `desired_joint_positions` (rad);
output `actuation` (N m, the plant's actuation order).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import BasicVector, LeafSystem

from locosoil.models.errors import ParameterError
from locosoil.models.robots.robot import (
    ACTUATED_JOINTS,
    ARM_JOINTS,
    LEG_NAMES,
    PAPER_SCALES,
    actuated_joint_indices,
    effort_limits,
    foot_frame_name,
)


@dataclasses.dataclass(frozen=True)
class JointPdParams:
    """Gains of the baseline. Per joint group; units N m/rad and N m s/rad."""

    leg_kp: float = 3000.0  # N m/rad
    leg_kd: float = 60.0  # N m s/rad
    arm_kp: float = 600.0  # N m/rad, base_yaw, shoulder_pitch, elbow
    arm_kd: float = 30.0  # N m s/rad
    wrist_kp: float = 20.0  # N m/rad
    wrist_kd: float = 0.5  # N m s/rad


def StaticBalance(plant, plant_context, feet=None):
    """Joint torques (N m, actuation order) and foot forces (N, 4 x 3, world) that hold the robot
    still at the context's configuration: 0 = tau_g + B tau + J_c^T F_c, least-norm F_c.
    `feet`: (Frame, point in it) per foot; default the paper robot's foot frames.

    The unactuated rows (the floating base's six, and a locked joint's) fix F_c (least norm among
    the solutions); the joint rows then give tau. Returns (tau, F_c).
    """
    world = plant.world_frame()
    if feet is None:
        feet = [(plant.GetFrameByName(foot_frame_name(leg)), np.zeros(3)) for leg in LEG_NAMES]
    J = np.vstack([plant.CalcJacobianTranslationalVelocity(plant_context, JacobianWrtVariable.kV, frame,
                                                           np.asarray(p, float), world, world)
                   for frame, p in feet])
    tau_g = plant.CalcGravityGeneralizedForces(plant_context)
    B = plant.MakeActuationMatrix()
    unactuated = np.where(~B.any(axis=1))[0]  # the floating base's six velocities (and a locked joint's)
    F = np.linalg.lstsq(J[:, unactuated].T, -tau_g[unactuated], rcond=None)[0]
    tau_full = -(tau_g + J.T @ F)  # = B tau on the actuated rows
    tau = np.linalg.lstsq(B, tau_full, rcond=None)[0]
    return tau, F.reshape(4, 3)


class JointPdController(LeafSystem):
    """Joint PD with a constant feedforward; see the module docstring.

    Args:
        plant: the finalized plant (read for joint indices and limits only).
        params: gains (the paper robot's joint groups).
        feedforward: tau_ff (N m, actuation order), e.g. from StaticBalance.
        gains: another robot's (kp, kd) per actuator (actuation order; RobotPdGains), in place of
            `params`; the joints are then the plant's actuated joints in actuation order.
    """

    def __init__(self, plant, params: JointPdParams, feedforward, gains=None):
        super().__init__()
        if gains is None:
            self._qi, self._vi = actuated_joint_indices(plant)
            n = len(ACTUATED_JOINTS)
            kp = np.full(n, params.leg_kp)
            kd = np.full(n, params.leg_kd)
            n_leg = n - len(ARM_JOINTS)
            kp[n_leg: n_leg + 3], kd[n_leg: n_leg + 3] = params.arm_kp, params.arm_kd
            kp[n_leg + 3:], kd[n_leg + 3:] = params.wrist_kp, params.wrist_kd
        else:
            joints = [plant.get_joint_actuator(a).joint() for a in plant.GetJointActuatorIndices()]
            self._qi = np.array([j.position_start() for j in joints])
            self._vi = np.array([j.velocity_start() for j in joints])
            kp, kd = (np.asarray(g, float) for g in gains)
            n = len(joints)
        nq, nv = plant.num_positions(), plant.num_velocities()
        self._kp, self._kd = kp, kd
        self._ff = np.asarray(feedforward, dtype=float).copy()
        self._limit = effort_limits(plant)
        self._nq = nq
        self._state_port = self.DeclareVectorInputPort("state", nq + nv)
        self._desired_port = self.DeclareVectorInputPort("desired_joint_positions", n)
        self.DeclareVectorOutputPort("actuation", n, self._CalcActuation)

    def _CalcActuation(self, context, output: BasicVector):
        x = self._state_port.Eval(context)
        q_d = self._desired_port.Eval(context)
        q, v = x[self._qi], x[self._nq + self._vi]
        tau = self._ff + self._kp * (q_d - q) - self._kd * v
        output.set_value(np.clip(tau, -self._limit, self._limit))


# The gain rule for any robot (issue 22): each gain is the paper robot's (JointPdParams) scaled by
# the load its joint holds, kp ~ the weight it carries times its lever, and kd by the paper's
# kd / kp ratio: legs kp = leg_kp (m g / 4) l_leg / (m g / 4 l_leg)_paper, the arm's first three
# joints and its wrist kp = arm_kp (or wrist_kp) (m_arm g r_arm) / (m_arm g r_arm)_paper.


def RobotPdGains(plant, spec, scales: dict, params: JointPdParams = JointPdParams()) -> tuple:
    """(kp, kd) per actuator, in actuation order, for the robot of `spec` by the rule above.
    `scales`: {"mass" (kg), "leg_length" (m, hip to foot, straight), "arm_mass" (kg, outboard of
    the arm's first joint), "arm_reach" (m)} (models.robots.loader.RobotScales)."""
    p = PAPER_SCALES
    leg = (scales["mass"] * scales["leg_length"]) / (p["mass"] * p["leg_length"])
    arm = (scales["arm_mass"] * scales["arm_reach"]) / (p["arm_mass"] * p["arm_reach"])
    groups = {j: (params.leg_kp * leg, params.leg_kd * leg) for j in spec.leg_joints()}
    groups.update({j: (params.arm_kp * arm, params.arm_kd * arm) for j in spec.arm.joints[:3]})
    groups.update({j: (params.wrist_kp * arm, params.wrist_kd * arm) for j in spec.arm.joints[3:]})
    kp, kd = [], []
    for a in plant.GetJointActuatorIndices():
        name = plant.get_joint_actuator(a).joint().name()
        if name not in groups:
            raise ParameterError(f"robot {spec.name}: the actuated joint {name!r} is neither a leg's nor the "
                                 "arm's: allowed actuators on legs.*.joints and arm.joints only")
        kp.append(groups[name][0])
        kd.append(groups[name][1])
    return np.array(kp), np.array(kd)
