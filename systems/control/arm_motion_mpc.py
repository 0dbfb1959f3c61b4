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
  `relinearize_angle` since the last linearization;
- torques by eq. 12: tau_arm = Jbar^T F_e.

Ports: input `state`, `target` (3, m, world), optional `target_velocity` (3, m/s, world: the
state is then the end effector's motion relative to the target); outputs `arm_torque` (6, N m, the arm's joints base to wrist),
`ee_force` (3, N, F_e), `status` ([solver status, solve time (ms), linearization count]).
"""


import dataclasses

import numpy as np

from locosoil.models.robots.robot import END_EFFECTOR, arm_joint_indices
from locosoil.systems.control.mpc_controller import MpcController, MpcMemory, MpcModel
from locosoil.systems.control.condensed_model import zoh_discretize
from locosoil.systems.control.linear_mpc import LinearMpc, MpcHorizon
from locosoil.systems.multibody.operational_space import CalcOperationalSpaceModel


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
    approach_time: float = 1.5  # s, minimum-jerk reference from the start to the target
    replan_distance: float = 0.05  # m: a target that jumps further between ticks starts a new approach
    solver: str = "osqp"


def ArmDoubleIntegrator(Lambda_inv, T: float):
    """(A, B, B_w) of the arm MPC's model, ZOH at period T (s): per axis a double integrator
    x_dd = Lambda^-1 F + a_hat; B_w takes the acceleration disturbance a_hat (3)."""
    A_c = np.zeros((6, 6))
    A_c[0:3, 3:6] = np.eye(3)
    B_c = np.zeros((6, 6))
    B_c[3:6, 0:3] = Lambda_inv
    B_c[3:6, 3:6] = np.eye(3)
    Ad, Bd = zoh_discretize(A_c, B_c, T)
    return Ad, Bd[:, :3], Bd[:, 3:]


def ArmModel(mpc: LinearMpc, A, B, T: float, T0: float):
    """The arm MPC and its model rebuilt at period T from a model (A, B) at period T0 (its
    velocity block is T0 Lambda^-1): returns (mpc, A, B, B_w)."""
    if not np.allclose(A[0:3, 3:6], T0 * np.eye(3)):
        raise ValueError("not the arm MPC's double-integrator model")
    A2, B2, Bw2 = ArmDoubleIntegrator(B[3:6] / T0, T)  # B's velocity rows are T0 Lambda^-1
    new = LinearMpc(6, 3, 6, MpcHorizon(T, mpc.N, mpc.Nc), Q=mpc.Q, R=mpc.R, u_min=mpc.u_min, u_max=mpc.u_max)
    new.SetModel(A2, B2, np.eye(6))
    return new, A2, B2, Bw2


class ArmMotionMpc(MpcController):
    """See the module docstring.

    Args:
        plant: the finalized plant (an internal context evaluates the OSF).
        params: ArmMotionMpcParams.
    """

    def __init__(self, plant, params: ArmMotionMpcParams):
        super().__init__()
        self._plant, self._params = plant, params
        self._ctx = plant.CreateDefaultContext()
        self._nq, self._nv = plant.num_positions(), plant.num_velocities()
        self._T = params.horizon.period
        self._arm_q, self._arm_v = arm_joint_indices(plant)
        f = params.f_max
        self._mpc = LinearMpc(
            6, 3, 6, params.horizon, Q=np.r_[np.full(3, params.q_position), np.full(3, params.q_velocity)],
            R=params.r_rate, u_min=np.full(3, -f), u_max=np.full(3, f), solver=params.solver,
        )
        self._mpc.Prepare()  # the QP's program built now, not in the first tick that needs it
        self._state_port = self.DeclareVectorInputPort("state", self._nq + self._nv)
        self._target_port = self.DeclareVectorInputPort("target", 3)
        # Optional: the target's velocity (m/s, world), for a target that moves (carried with the
        # trunk); unconnected, the target is taken at rest.
        self._target_velocity_port = self.DeclareVectorInputPort("target_velocity", 3)
        # start: where (m, world) and when (s) the current approach began; goal: its target.
        self._DeclarePackedState(dict(tau=6, F=3, status=3, a_hat=3, x_prev=6, start=4, goal=3, started=1), self._T)
        for name, key in (("arm_torque", "tau"), ("ee_force", "F"), ("status", "status")):
            self._DeclareHeldOutput(name, key)

    def _Linearize(self, Lambda, q_arm) -> MpcModel:
        A, B, Bw = ArmDoubleIntegrator(np.linalg.inv(Lambda), self._T)
        q_arm = np.array(q_arm)
        q_arm.setflags(write=False)
        return MpcModel(self._mpc.Condense(A, B, np.eye(6)), np.array(Bw), q_arm)

    def _Tick(self, context):
        P, S = self._params, self._slices
        x = self._state_port.Eval(context)
        target = self._target_port.Eval(context)
        xd = context.get_discrete_state(self._xd).CopyToVector()
        memory = self.memory(context)
        self._plant.SetPositionsAndVelocities(self._ctx, x)  # scratch: fully overwritten here
        osf = CalcOperationalSpaceModel(self._plant, self._ctx, frames=(END_EFFECTOR,),
                                        selection=self._arm_v, free=self._arm_v)
        task = osf.task(END_EFFECTOR)
        q_arm = x[self._arm_q]
        model = memory.model
        linearizations = xd[S["status"]][2]
        if model is None or np.max(np.abs(q_arm - model.point)) > P.relinearize_angle:
            model = self._Linearize(task.Lambda, q_arm)
            linearizations += 1
        A, B, Bw = model.condensed.A, model.condensed.B, model.Bw
        v_target = (self._target_velocity_port.Eval(context) if self._target_velocity_port.HasValue(context)
                    else np.zeros(3))
        xm = np.concatenate([task.p_W - target, task.v_W - v_target])  # relative to the target
        a_hat = xd[S["a_hat"]].copy()
        started = xd[S["started"]][0] != 0.0
        # A target that moves little between ticks (one carried with the trunk) is tracked along
        # the current approach; a jump starts a new one from where the end effector is.
        new_goal = not started or np.linalg.norm(target - xd[S["goal"]]) > P.replan_distance
        start = np.r_[task.p_W, context.get_time()] if new_goal else xd[S["start"]].copy()
        r = self.Reference(start[:3] - target, context.get_time() - start[3])
        if started:
            u_prev = xd[S["F"]]
            pred = A @ xd[S["x_prev"]] + B @ u_prev + Bw @ a_hat
            a_hat += P.observer_gain * (xm[3:6] - pred[3:6]) / self._T
        else:
            u_prev = np.zeros(3)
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
        out[S["goal"]] = target
        out[S["started"]] = 1.0
        return out, MpcMemory(model, sol.plan)

    def Reference(self, e0, t):
        """The output reference over the horizon (N x 6): a minimum-jerk path from the error e0
        (m, at t = 0) to zero in `approach_time`, sampled at t + T, ..., t + N T."""
        P = self._params
        out = np.zeros((self._mpc.N, 6))
        if P.approach_time > 0:
            tau = np.clip((t + self._T * np.arange(1, self._mpc.N + 1)) / P.approach_time, 0.0, 1.0)
            s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
            s_dot = 30.0 * tau**2 * (1.0 - 2.0 * tau + tau**2) / P.approach_time
        else:
            s, s_dot = np.ones(self._mpc.N), np.zeros(self._mpc.N)
        out[:, 0:3] = np.outer(1.0 - s, e0)
        out[:, 3:6] = -np.outer(s_dot, e0)
        return out
