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

The gripper's whole pose (`pose=True`): on all six arm joints,
    tau = J^T [K_p (p_WT - p_WE) + K_d (v_WT - v_WE); K_r (-e_R) + K_w (w_WT - w_WE)],
J the spatial Jacobian (translational rows first), e_R the rotation vector of R_WE R_WT^T.
Its rotational gains are held 1 ms on the gripper's smallest rotational inertia I (the paper
wrist's and the Z1's: 8e-4 kg m^2), where a discrete damper is stable for K_w h / I < 2: 0.75
here. Measured holding while trotting 0.3 m on sand, B1 + Z1: K_w 0.3 N m s/rad (K_r 30) 3.96 deg,
0.6 (K_r 60) 2.36 deg; the paper robot with K_w 3 (K_p, K_d times (0.1 m)^2) chattered (11.3 deg;
7.7 deg with the position alone). Gains shaped by the operational-space inertia (the same
bandwidth, 150 rad/s, on every axis) held the B1's to 3.14 deg and 7.6 mm: not kept.

Ports: inputs `state` ([q; v]), `target` (3, m), `target_velocity` (3, m/s); with `pose`, also
`target_orientation` (4, quaternion wxyz of R_WT) and `target_angular_velocity` (3, rad/s);
output `arm_torque` (6, N m, the arm's joints base to wrist; zero on the wrist without `pose`).
State (discrete): the held torque.
"""

import dataclasses

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

from locosoil.models.robots.robot import END_EFFECTOR, N_ARM_POSITION, arm_joint_indices
from locosoil.systems.control.arm_motion_mpc import quaternion_rotation, rotation_vector


@dataclasses.dataclass
class ArmImpedanceParams:
    kp: float = 20000.0  # N/m
    kd: float = 300.0  # N s/m
    period: float = 0.001  # s
    kr: float = 60.0  # N m/rad, the pose's rotation (pose=True)
    kw: float = 0.6  # N m s/rad


class ArmImpedance(LeafSystem):
    """Args: plant (finalized, the controllers' model), params (ArmImpedanceParams), pose (the
    gripper's whole pose, on all six joints)."""

    def __init__(self, plant, params: ArmImpedanceParams = None, pose: bool = False):
        super().__init__()
        self._p = params or ArmImpedanceParams()
        self._pose = bool(pose)
        self._plant = plant
        self._ctx = plant.CreateDefaultContext()  # scratch, overwritten before every use
        self._frame = plant.GetFrameByName(END_EFFECTOR)
        self._world, self._origin = plant.world_frame(), np.zeros(3)
        self._nq = plant.num_positions()
        arm_v = arm_joint_indices(plant)[1]
        self._n_arm = len(arm_v)
        self._vi = arm_v if pose else arm_v[:N_ARM_POSITION]  # the joints that place (and turn) the end effector
        self._rows = np.arange(len(self._vi))
        self._state = self.DeclareVectorInputPort("state", plant.num_positions() + plant.num_velocities())
        self._target = self.DeclareVectorInputPort("target", 3)
        self._target_velocity = self.DeclareVectorInputPort("target_velocity", 3)
        if pose:
            self._orientation = self.DeclareVectorInputPort("target_orientation", 4)
            self._angular_velocity = self.DeclareVectorInputPort("target_angular_velocity", 3)
        self._tau = self.DeclareDiscreteState(self._n_arm)
        self.DeclarePeriodicDiscreteUpdateEvent(self._p.period, 0.0, self._Update)
        self.DeclareStateOutputPort("arm_torque", self._tau)

    def Torque(self, x, p_WT, v_WT, R_WT=None, w_WT=None) -> np.ndarray:
        """The arm torque (6, N m) at plant state x for a target p_WT (m) moving at v_WT (m/s);
        with `pose`, its orientation R_WT (3 x 3) turning at w_WT (rad/s)."""
        plant, ctx, P = self._plant, self._ctx, self._p
        plant.SetPositionsAndVelocities(ctx, x)
        X_WE = self._frame.CalcPoseInWorld(ctx)
        if self._pose:
            Js = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV, self._frame, self._origin,
                                                   self._world, self._world)
            J = np.vstack([Js[3:6], Js[0:3]])
        else:
            J = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, self._frame, self._origin,
                                                        self._world, self._world)
        V = J @ x[self._nq:]
        F = P.kp * (np.asarray(p_WT) - X_WE.translation()) + P.kd * (np.asarray(v_WT) - V[0:3])
        if self._pose:
            e_R = rotation_vector(X_WE.rotation().matrix() @ np.asarray(R_WT).T)
            F = np.r_[F, -P.kr * e_R + P.kw * (np.asarray(w_WT) - V[3:6])]
        tau = np.zeros(self._n_arm)
        tau[self._rows] = J[:, self._vi].T @ F
        return tau

    def _Update(self, context, discrete_state):
        pose = ()
        if self._pose:
            pose = (quaternion_rotation(self._orientation.Eval(context)), self._angular_velocity.Eval(context))
        tau = self.Torque(self._state.Eval(context), self._target.Eval(context), self._target_velocity.Eval(context),
                          *pose)
        discrete_state.get_mutable_vector(self._tau).SetFromVector(tau)
