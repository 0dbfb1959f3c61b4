"""ArmMotionMpc: motion control of the arm's end effector to a world-frame target (Section III-B).

Every T = 0.02 s:
- the OSF of the arm (eqs. 5-10 on the arm's six joints, the trunk held by the legs) gives
  Lambda, mu, p and Jbar at the current state;
- model: Lambda x_dd + mu + p = F_e (eq. 9), decoupled by compensation F_e = F + mu + p, so
  that x_dd = Lambda^-1 F + a_hat: per axis a double integrator driven through Lambda^-1;
  state x (6) = [p_WE - p_target, v_WE] (m, m/s, world), input F (3, N), output y = x;
- offset-free: a_hat (3, m/s^2) is an acceleration disturbance estimated every tick from the
  velocity innovation and carried in the model's affine term: trunk motion, gravity-model error
  and the 20 ms hold leave no steady-state offset;
- reference: a minimum-jerk path from where the end effector starts to the target in
  `approach_time`, previewed over the horizon (the arm's reaction on the trunk stays small, so
  the feet do not slip); when the `target` input jumps by more than `replan_distance`, a new
  path starts from where the end effector is then (a target moving smoothly, as one carried in
  the trunk frame, is tracked along the current path);
- constraints: |F| <= f_max per axis;
- re-linearization rule: Lambda (hence B) is rebuilt when any arm joint moved more than
  `relinearize_angle` since the last linearization, or when the task's mobility Lambda^-1 moved
  by more than `relinearize_mobility` relative to the one in use (the largest |e - 1| over the
  eigenvalues e of L0^-1/2 Lambda^-1 L0^-1/2, L0 the model's Lambda^-1: near a singularity
  its small eigenvalue changes many times faster than the joints move). Walking 0.3 m with its
  gripper's pose held in world, the Go2 + Z1's Z1 passes its wrist's singularity (joint5 near 0:
  J's least singular value 0.033 to 0.0006 and back over 0.05 rad of the joints): with the
  angle alone the model went stale there, the observer's rotational a_hat jumped to 77 rad/s^2,
  the MPC's force hit its bound, and the gripper went 12.8 mm off (2.9 mm with the rule);
- torques by eq. 12: tau_arm = Jbar^T F_e.

The gripper's whole pose (`pose=True`, issue 22): the task is 6-D (the OSF's spatial task, its
Lambda 6 x 6), the state x (12) = [p_WE - p_target, e_R, v_WE - v_target, w_WE - w_target] with
e_R the rotation vector of R_WE R_WT^T (rad, world: R_WE = exp(e_R) R_WT; near 180 deg its axis
flips, so a target about pi from the gripper's orientation has no continuous path: turn it in two
targets), the input [F; M] (6: N, N m) bounded
per axis by f_max and m_max; the rotation's reference shrinks e_R along its axis (the geodesic)
on the same minimum-jerk time law, and the arm's six joints all take Jbar^T F_e (the wrist's
PD of the whole-body command is then off). Rotational weights: an error of 0.1 rad costs as one
of 1 cm (the gripper's reach over its wrist is of that order).

Ports: input `state`, `target` (3, m, world), optional `target_velocity` (3, m/s, world: the
state is then the end effector's motion relative to the target); with `pose`, also
`target_orientation` (4, the quaternion wxyz of R_WT) and optional `target_angular_velocity`
(3, rad/s, world); outputs `arm_torque` (6, N m, the arm's joints base to wrist), `ee_force`
(3 or 6, N and N m, F_e), `status` ([solver status, solve time (ms), linearization count]).
"""


import dataclasses

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RotationMatrix

from locosoil.models.robots.robot import END_EFFECTOR, arm_joint_indices
from locosoil.systems.control.mpc_controller import MpcController, MpcMemory, MpcModel
from locosoil.systems.control.condensed_model import zoh_discretize
from locosoil.systems.control.linear_mpc import LinearMpc, MpcHorizon
from locosoil.systems.multibody.operational_space import CalcOperationalSpaceModel
from locosoil.systems.multibody.task_terms import CompiledTaskTerms


@dataclasses.dataclass
class ArmMotionMpcParams:
    """Weights and limits; the same for every terrain."""

    horizon: MpcHorizon = dataclasses.field(default_factory=MpcHorizon)  # period, prediction, control
    q_position: float = 1e4  # 1/m^2
    q_velocity: float = 1e2  # s^2/m^2
    r_rate: float = 1e-4  # 1/N^2, input rate (eq. 11)
    f_max: float = 60.0  # N per axis
    observer_gain: float = 0.3  # fraction of the innovation taken each tick
    relinearize_angle: float = 0.05  # rad
    relinearize_mobility: float = 0.1  # the task's Lambda^-1 moved by this fraction (see the docstring)
    approach_time: float = 1.5  # s, minimum-jerk reference from the start to the target
    replan_distance: float = 0.05  # m: a target that jumps further between ticks starts a new approach
    solver: str = "osqp"
    # The pose task's rotation (pose=True): q_position (0.1 m)^2, q_velocity (0.1 m)^2, r_rate / (0.1 m)^2.
    q_rotation: float = 1e2  # 1/rad^2
    q_angular_velocity: float = 1.0  # s^2/rad^2
    r_moment_rate: float = 1e-2  # 1/(N m)^2
    m_max: float = 10.0  # N m per axis (half the paper wrist's 20 N m)
    replan_angle: float = 0.1  # rad: an orientation target that turns further between ticks starts a new approach


def rotation_vector(R) -> np.ndarray:
    """The rotation vector (3, rad: axis times angle in [0, pi]) of the rotation matrix R (3 x 3)."""
    a = RotationMatrix(np.asarray(R, float)).ToAngleAxis()
    return a.axis() * a.angle()


def quaternion_rotation(wxyz) -> np.ndarray:
    """The rotation matrix (3 x 3) of a quaternion [w, x, y, z] (normalized here)."""
    q = np.asarray(wxyz, float)
    return RotationMatrix(Quaternion(q / np.linalg.norm(q))).matrix()


def ArmDoubleIntegrator(Lambda_inv, T: float, damping=None):
    """(A, B, B_w) of the arm MPC's model, ZOH at period T (s): per axis of the task (k = 3, or 6
    for the pose) a double integrator x_dd = Lambda^-1 F + a_hat (- C_d x_dot with the joints'
    damping in task space, `damping` C_d (k x k, 1/s)); B_w takes the acceleration disturbance
    a_hat (k)."""
    k = Lambda_inv.shape[0]
    A_c = np.zeros((2 * k, 2 * k))
    A_c[0:k, k:] = np.eye(k)
    if damping is not None:
        A_c[k:, k:] = -np.asarray(damping, float)
    B_c = np.zeros((2 * k, 2 * k))
    B_c[k:, 0:k] = Lambda_inv
    B_c[k:, k:] = np.eye(k)
    Ad, Bd = zoh_discretize(A_c, B_c, T)
    return Ad, Bd[:, :k], Bd[:, k:]


def ArmModel(mpc: LinearMpc, A, B, T: float, T0: float):
    """The arm MPC and its model rebuilt at period T from a model (A, B) at period T0 (its
    velocity block is T0 Lambda^-1): returns (mpc, A, B, B_w)."""
    k = A.shape[0] // 2
    if not np.allclose(A[0:k, k:], T0 * np.eye(k)):
        raise ValueError("not the arm MPC's double-integrator model")
    if not np.allclose(A[k:, k:], np.eye(k)):
        raise ValueError("the arm MPC's model with the joints' damping (the pose) is not rebuilt at another period")
    A2, B2, Bw2 = ArmDoubleIntegrator(B[k:] / T0, T)  # B's velocity rows are T0 Lambda^-1
    new = LinearMpc(2 * k, k, 2 * k, MpcHorizon(T, mpc.N, mpc.Nc), Q=mpc.Q, R=mpc.R, u_min=mpc.u_min,
                    u_max=mpc.u_max)
    new.SetModel(A2, B2, np.eye(2 * k))
    return new, A2, B2, Bw2


class ArmMotionMpc(MpcController):
    """See the module docstring.

    Args:
        plant: the finalized plant (an internal context evaluates the OSF).
        params: ArmMotionMpcParams.
        pose: the gripper's whole pose (6-D task) instead of its point.
        joint_damping: with `pose`, the damping (6, N m s/rad) the whole-body command puts on the
            arm's joints (WholeBodyCommandGains.ArmDamping), in the model as C_d = J M^-1 D J^-1:
            on the wrist's small inertia it dominates (paper robot: 8e-4 kg m^2 against 0.5
            N m s/rad, a 1.6 ms time constant), and left out the gripper turned 5 deg during a
            reach and took 3 s to come back (measured).
    """

    def __init__(self, plant, params: ArmMotionMpcParams, pose: bool = False, joint_damping=None):
        super().__init__()
        self._plant, self._params, self._pose = plant, params, bool(pose)
        self._damping = None if joint_damping is None else np.diag(np.asarray(joint_damping, float))
        self._ctx = plant.CreateDefaultContext()
        self._tree = CompiledTaskTerms(plant, (END_EFFECTOR,))  # the OSF's terms in one compiled call (or None)
        self._nq, self._nv = plant.num_positions(), plant.num_velocities()
        self._T = params.horizon.period
        self._arm_q, self._arm_v = arm_joint_indices(plant)
        P, k = params, 6 if pose else 3
        self._k = k
        rot = lambda a, b: np.r_[np.full(3, a), np.full(3, b)] if pose else np.full(3, a)
        self._mpc = LinearMpc(
            2 * k, k, 2 * k, params.horizon, Q=np.r_[rot(P.q_position, P.q_rotation), rot(P.q_velocity, P.q_angular_velocity)],
            R=rot(P.r_rate, P.r_moment_rate), u_min=-rot(P.f_max, P.m_max), u_max=rot(P.f_max, P.m_max),
            solver=params.solver,
        )
        self._mpc.Prepare()  # the QP's program built now, not in the first tick that needs it
        self._state_port = self.DeclareVectorInputPort("state", self._nq + self._nv)
        self._target_port = self.DeclareVectorInputPort("target", 3)
        # Optional: the target's velocity (m/s, world), for a target that moves (carried with the
        # trunk); unconnected, the target is taken at rest.
        self._target_velocity_port = self.DeclareVectorInputPort("target_velocity", 3)
        if pose:
            self._orientation_port = self.DeclareVectorInputPort("target_orientation", 4)
            self._angular_velocity_port = self.DeclareVectorInputPort("target_angular_velocity", 3)
        # start: where (m, world) and when (s) the current approach began, and (pose) the
        # gripper's orientation then (quaternion); goal: its target (and orientation).
        o = 4 if pose else 0
        self._DeclarePackedState(dict(tau=6, F=k, status=3, a_hat=k, x_prev=2 * k, start=4 + o, goal=3 + o,
                                      started=1), self._T)
        for name, key in (("arm_torque", "tau"), ("ee_force", "F"), ("status", "status")):
            self._DeclareHeldOutput(name, key)

    @property
    def pose(self) -> bool:
        return self._pose

    def _Linearize(self, Lambda, q_arm, osf=None, J=None) -> MpcModel:
        C_d = None
        if self._pose and self._damping is not None:  # the joints' damping in task space
            C_d = J @ osf.Minv @ self._damping @ np.linalg.pinv(J, rcond=1e-6)
        Lambda_inv = np.linalg.inv(Lambda)
        A, B, Bw = ArmDoubleIntegrator(Lambda_inv, self._T, C_d)
        q_arm = np.array(q_arm)
        q_arm.setflags(write=False)
        w, V = np.linalg.eigh(0.5 * (Lambda_inv + Lambda_inv.T))
        root = (V / np.sqrt(np.maximum(w, 1e-300))) @ V.T  # L0^-1/2
        return MpcModel(self._mpc.Condense(A, B, np.eye(2 * self._k)), np.array(Bw), q_arm, (root,))

    def _MobilityMoved(self, model, Lambda) -> bool:
        """Whether the task's Lambda^-1 moved by more than relinearize_mobility from the model's."""
        root = model.terms[0]
        e = np.linalg.eigvalsh(root @ np.linalg.inv(Lambda) @ root)
        return float(np.max(np.abs(e - 1.0))) > self._params.relinearize_mobility

    def _Tick(self, context):
        P, S = self._params, self._slices
        x = self._state_port.Eval(context)
        target = self._target_port.Eval(context)
        xd = context.get_discrete_state(self._xd).CopyToVector()
        memory = self.memory(context)
        self._plant.SetPositionsAndVelocities(self._ctx, x)  # scratch: fully overwritten here
        osf = CalcOperationalSpaceModel(self._plant, self._ctx, frames=(END_EFFECTOR,), selection=self._arm_v,
                                        free=self._arm_v, spatial=(END_EFFECTOR,) if self._pose else (), tree=self._tree)
        task = osf.task(END_EFFECTOR)
        q_arm = x[self._arm_q]
        model = memory.model
        linearizations = xd[S["status"]][2]
        if (model is None or np.max(np.abs(q_arm - model.point)) > P.relinearize_angle
                or self._MobilityMoved(model, task.Lambda)):
            model = self._Linearize(task.Lambda, q_arm, osf, task.J)
            linearizations += 1
        A, B, Bw = model.condensed.A, model.condensed.B, model.Bw
        v_target = (self._target_velocity_port.Eval(context) if self._target_velocity_port.HasValue(context)
                    else np.zeros(3))
        xm = np.concatenate([task.p_W - target, task.v_W - v_target])  # relative to the target
        a_hat = xd[S["a_hat"]].copy()
        started = xd[S["started"]][0] != 0.0
        # A target that moves little between ticks (one carried with the trunk) is tracked along
        # the current approach; a jump starts a new one from where the end effector is.
        goal = target
        new_goal = not started or np.linalg.norm(target - xd[S["goal"]][0:3]) > P.replan_distance
        if self._pose:
            q_T = np.asarray(self._orientation_port.Eval(context), float)
            R_WT = quaternion_rotation(q_T)
            w_T = (self._angular_velocity_port.Eval(context) if self._angular_velocity_port.HasValue(context)
                   else np.zeros(3))
            xm = np.r_[xm[0:3], rotation_vector(task.R_W @ R_WT.T), xm[3:6], task.w_W - w_T]
            goal = np.r_[target, q_T]
            new_goal = new_goal or (started and np.linalg.norm(
                rotation_vector(quaternion_rotation(xd[S["goal"]][3:7]) @ R_WT.T)) > P.replan_angle)
        here = np.r_[task.p_W, context.get_time()]
        if self._pose:
            here = np.r_[here, RotationMatrix(task.R_W).ToQuaternion().wxyz()]
        start = here if new_goal else xd[S["start"]].copy()
        e0 = start[:3] - target
        if self._pose:
            e0 = np.r_[e0, rotation_vector(quaternion_rotation(start[4:8]) @ R_WT.T)]
        r = self.Reference(e0, context.get_time() - start[3])
        k = self._k
        if started:
            u_prev = xd[S["F"]]
            pred = A @ xd[S["x_prev"]] + B @ u_prev + Bw @ a_hat
            a_hat += P.observer_gain * (xm[k:] - pred[k:]) / self._T
        else:
            u_prev = np.zeros(k)
        sol = self._mpc.SolveWith(model.condensed, xm, r, u_prev, w=Bw @ a_hat, plan=memory.plan,
                                  fail=self._Failing(context))
        F_e = sol.u + task.mu + task.p  # compensation (eq. 9)
        tau = task.Jbar.T @ F_e  # eq. 12
        out = xd
        out[S["tau"]] = tau
        out[S["F"]] = sol.u
        out[S["status"]] = [sol.status, 1e3 * sol.solve_time, linearizations]
        out[S["a_hat"]] = a_hat
        out[S["x_prev"]] = xm
        out[S["start"]] = start
        out[S["goal"]] = goal
        out[S["started"]] = 1.0
        return out, MpcMemory(model, sol.plan)

    def Reference(self, e0, t):
        """The output reference over the horizon (N x 2k): a minimum-jerk path from the error e0
        (k: m, and rad for the pose's rotation vector; at t = 0) to zero in `approach_time`,
        sampled at t + T, ..., t + N T."""
        P, k = self._params, self._k
        out = np.zeros((self._mpc.N, 2 * k))
        if P.approach_time > 0:
            tau = np.clip((t + self._T * np.arange(1, self._mpc.N + 1)) / P.approach_time, 0.0, 1.0)
            s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
            s_dot = 30.0 * tau**2 * (1.0 - 2.0 * tau + tau**2) / P.approach_time
        else:
            s, s_dot = np.ones(self._mpc.N), np.zeros(self._mpc.N)
        out[:, 0:k] = np.outer(1.0 - s, e0)
        out[:, k:] = -np.outer(s_dot, e0)
        return out
