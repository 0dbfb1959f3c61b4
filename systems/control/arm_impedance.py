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
import math

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

from locosoil.models.robots.robot import END_EFFECTOR, N_ARM_POSITION, N_LEG_ACTUATORS, arm_joint_indices, floating_body
from locosoil.systems.control.arm_motion_mpc import quaternion_rotation, rotation_vector
from locosoil.systems.multibody import serial_arm
from locosoil.systems.multibody.serial_arm import SerialArmChain, arm_kinematics
from locosoil.systems.multibody.serial_leg import FlushStaleCallers

try:  # numba is the `fast` extra; without it the kernel is plain Python (slow, same results)
    from numba import njit
except ImportError:  # pragma: no cover - exercised where numba is absent
    def njit(*args, **kwargs):
        return (lambda f: f) if not args or not callable(args[0]) else args[0]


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
        # The end effector's kinematics, compiled (serial_arm; `TorqueFromPlant`, the plant's, is
        # its reference): the arm's joints as a chain from the trunk, and scratch outputs.
        names = [plant.get_joint_actuator(a).joint().name() for a in plant.GetJointActuatorIndices()][N_LEG_ACTUATORS:]
        self._arm = SerialArmChain(plant, floating_body(plant), names, self._frame)
        self._R_WE, self._p_WE, self._V_WE = np.zeros((3, 3)), np.zeros(3), np.zeros(6)
        self._J_arm = np.zeros((6, self._n_arm))
        self._gains = np.array([self._p.kp, self._p.kd, self._p.kr, self._p.kw])
        self._no_R, self._no_w = np.eye(3), np.zeros(3)  # a point target's unread orientation
        self._state = self.DeclareVectorInputPort("state", plant.num_positions() + plant.num_velocities())
        self._target = self.DeclareVectorInputPort("target", 3)
        self._target_velocity = self.DeclareVectorInputPort("target_velocity", 3)
        if pose:
            self._orientation = self.DeclareVectorInputPort("target_orientation", 4)
            self._angular_velocity = self.DeclareVectorInputPort("target_angular_velocity", 3)
        self._tau = self.DeclareDiscreteState(self._n_arm)
        self.DeclarePeriodicDiscreteUpdateEvent(self._p.period, 0.0, self._Update)
        self.DeclareStateOutputPort("arm_torque", self._tau)
        self.Torque(plant.GetPositionsAndVelocities(self._ctx), np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3))  # loaded now

    def Torque(self, x, p_WT, v_WT, R_WT=None, w_WT=None) -> np.ndarray:
        """The arm torque (6, N m) at plant state x for a target p_WT (m) moving at v_WT (m/s);
        with `pose`, its orientation R_WT (3 x 3) turning at w_WT (rad/s). The compiled chain's
        kinematics; `TorqueFromPlant` is the same from the plant's."""
        tau = np.zeros(self._n_arm)
        impedance_torque(np.asarray(x, float), self._nq, *self._arm, np.asarray(p_WT, float), np.asarray(v_WT, float),
                         self._no_R if R_WT is None else np.asarray(R_WT, float),
                         self._no_w if w_WT is None else np.asarray(w_WT, float), self._gains, len(self._vi),
                         self._pose, self._R_WE, self._p_WE, self._V_WE, self._J_arm, tau)
        return tau

    def TorqueFromPlant(self, x, p_WT, v_WT, R_WT=None, w_WT=None) -> np.ndarray:
        """`Torque` from the plant's kinematics (the reference)."""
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


@njit(cache=True)
def impedance_torque(x, nq, chain, qi, vi, p_WT, v_WT, R_WT, w_WT, gains, n_act, pose, R_WE, p_WE, V_WE, J, tau):
    """tau[:n_act] (N m) = J^T F of the first n_act arm joints at plant state x (ArmImpedance's law;
    gains [K_p, K_d, K_r, K_w]); R_WE, p_WE, V_WE, J: scratch (serial_arm.arm_kinematics)."""
    arm_kinematics(x, nq, chain, qi, vi, R_WE, p_WE, V_WE, J)
    F = np.zeros(6)
    for r in range(3):
        F[r] = gains[0] * (p_WT[r] - p_WE[r]) + gains[1] * (v_WT[r] - V_WE[r])
    if pose:
        E = np.empty((3, 3))  # R_WE R_WT^T, whose rotation vector e_R is the error
        for r in range(3):
            for c in range(3):
                E[r, c] = R_WE[r, 0] * R_WT[c, 0] + R_WE[r, 1] * R_WT[c, 1] + R_WE[r, 2] * R_WT[c, 2]
        # its quaternion (w >= 0), then e_R = 2 atan2(|v|, w) v / |v|
        tr = E[0, 0] + E[1, 1] + E[2, 2]
        if tr > 0.0:
            w = 0.5 * math.sqrt(1.0 + tr)
            v0, v1, v2 = (E[2, 1] - E[1, 2]) / (4 * w), (E[0, 2] - E[2, 0]) / (4 * w), (E[1, 0] - E[0, 1]) / (4 * w)
        else:
            k = 0 if E[0, 0] >= E[1, 1] and E[0, 0] >= E[2, 2] else (1 if E[1, 1] >= E[2, 2] else 2)
            i, j = (k + 1) % 3, (k + 2) % 3
            d = 0.5 * math.sqrt(max(1.0 + E[k, k] - E[i, i] - E[j, j], 0.0))
            v = np.zeros(3)
            v[k] = d
            v[i] = (E[i, k] + E[k, i]) / (4 * d)
            v[j] = (E[j, k] + E[k, j]) / (4 * d)
            w = (E[j, i] - E[i, j]) / (4 * d)
            if w < 0.0:
                w, v = -w, -v
            v0, v1, v2 = v[0], v[1], v[2]
        s = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        g = 2.0 * math.atan2(s, w) / s if s > 1e-15 else 2.0
        e = (g * v0, g * v1, g * v2)
        for r in range(3):
            F[3 + r] = -gains[2] * e[r] + gains[3] * (w_WT[r] - V_WE[3 + r])
    rows = 6 if pose else 3
    for c in range(n_act):
        acc = 0.0
        for r in range(rows):
            acc += J[r, c] * F[r]
        tau[c] = acc


FlushStaleCallers(impedance_torque, sources=[serial_arm.__file__])  # its cache holds serial_arm's kinematics
