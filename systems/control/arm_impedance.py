"""ArmImpedance: an operational-space impedance of the gripper at a fast rate, under the arm MPC,
for holding the gripper while the base walks (the arm MPC's 50 Hz leaves the trot's 5 Hz trunk
bounce a few millimetres; the swing legs are the same arrangement).

Every `period` (1 ms, 1 kHz) it reads the plant state and the arm's target (position, velocity; world)
and commands, on the arm's base_yaw, shoulder_pitch and elbow (the joints that move the end
effector; the wrist orients it),
    tau = J^T (K_p (p_WT - p_WE) + K_d (v_WT - v_WE)),
J the end effector's translational Jacobian (world) w.r.t. those joints' rates. It is a spring
to the point the MPC drives to, so it leaves the MPC's steady state unchanged; the MPC's
offset-free estimate absorbs what it adds in between.

Ports: inputs `state` ([q; v]), `target` (3, m), `target_velocity` (3, m/s); output `arm_torque`
(6, N m, the arm's joints base to wrist; zero on the wrist). State (discrete): the held torque.
"""

import dataclasses

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

from locosoil.models.robots.robot import END_EFFECTOR, N_ARM_POSITION, arm_joint_indices


@dataclasses.dataclass
class ArmImpedanceParams:
    kp: float = 20000.0  # N/m
    kd: float = 300.0  # N s/m
    period: float = 0.001  # s


class ArmImpedance(LeafSystem):
    """Args: plant (finalized, the controllers' model), params (ArmImpedanceParams)."""

    def __init__(self, plant, params: ArmImpedanceParams = None):
        super().__init__()
        self._p = params or ArmImpedanceParams()
        self._plant = plant
        self._ctx = plant.CreateDefaultContext()  # scratch, overwritten before every use
        self._frame = plant.GetFrameByName(END_EFFECTOR)
        self._world, self._origin = plant.world_frame(), np.zeros(3)
        self._nq = plant.num_positions()
        arm_v = arm_joint_indices(plant)[1]
        self._n_arm = len(arm_v)
        self._vi = arm_v[:N_ARM_POSITION]  # the joints that place the end effector
        self._rows = np.arange(N_ARM_POSITION)
        self._state = self.DeclareVectorInputPort("state", plant.num_positions() + plant.num_velocities())
        self._target = self.DeclareVectorInputPort("target", 3)
        self._target_velocity = self.DeclareVectorInputPort("target_velocity", 3)
        self._tau = self.DeclareDiscreteState(self._n_arm)
        self.DeclarePeriodicDiscreteUpdateEvent(self._p.period, 0.0, self._Update)
        self.DeclareStateOutputPort("arm_torque", self._tau)

    def Torque(self, x, p_WT, v_WT) -> np.ndarray:
        """The arm torque (6, N m) at plant state x for a target p_WT (m) moving at v_WT (m/s)."""
        plant, ctx = self._plant, self._ctx
        plant.SetPositionsAndVelocities(ctx, x)
        p_WE = self._frame.CalcPoseInWorld(ctx).translation()
        J = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, self._frame, self._origin,
                                                    self._world, self._world)
        v_WE = J @ x[self._nq:]
        F = self._p.kp * (np.asarray(p_WT) - p_WE) + self._p.kd * (np.asarray(v_WT) - v_WE)
        tau = np.zeros(self._n_arm)
        tau[self._rows] = J[:, self._vi].T @ F
        return tau

    def _Update(self, context, discrete_state):
        tau = self.Torque(self._state.Eval(context), self._target.Eval(context), self._target_velocity.Eval(context))
        discrete_state.get_mutable_vector(self._tau).SetFromVector(tau)
