"""LegForceMpc: force control on the legs that holds the trunk on deformable ground (Section III-B).

Every T = 0.02 s it reads the plant state, evaluates the OSF model and solves a LinearMpc whose
model is the trunk's dynamics with the robot-soil interaction:
- state x (16): trunk position error p_WB - p_ref (m), orientation error theta (rad, rotation
  vector of R_WB R_ref^T), trunk angular and linear velocity w_WB, v_WB (world), and each foot's
  sinkage d_i (m, LEG_NAMES order; below the ground the controller sees: z = 0, or its height map);
- input u (12): the ground reaction on each foot, f_i (N, world);
- dynamics: the trunk's acceleration under the leg torques of eq. 12 with the feet held by the
  soil, from the contact-consistent OSF (`TrunkResponse`): [w_dot; v_dot] = Psi f + a0 + d_hat,
  through the contact-space inertia Lambda_c = (J_c M^-1 J_c^T)^-1. (The composite inertia of
  the locked robot, the base block of M, overestimates the trunk's inertia ~2.5x in pitch when
  the joints are torque-controlled, and its MPC went unstable within 0.2 s); and
  the soil's spring-damper linearized at the current penetration (eq. 3/4),
      B_i d_i_dot + K_i d_i = f_z,i,   K_i = df/dd, B_i = df/dd_dot at d_i;
- offset-free: d_hat (6, rad/s^2 and m/s^2 on the base) is a disturbance estimated every tick from the
  velocity innovation and carried in the model's affine term, so a constant model error (the arm's
  reaction, the legs' own dynamics, soil mismatch) leaves no steady-state offset;
- constraints: f_z >= f_min (unilateral), friction pyramid |f_x| + |f_y| <= mu f_z, inscribed in
  Coulomb's cone (on a ground map in the frame of the ground under the foot: `friction_pyramid`), leg torque
  limits through J^T (|-J_i^T f_i - tau_g,i| <= tau_max), sinkage d_i <= max(max_sinkage, d_i now)
  (a foot that a plastic soil holds deeper than the bound may not be pushed deeper, but a bound
  below its depth left no feasible plan: measured, 60-95 mm in dry sand under a learnt soft law,
  every tick failed and the trot fell);
- re-linearization rule: (A, B) are rebuilt when a foot's lever arm r_i moved more than
  `relinearize_distance`, or the trunk rotated more than `relinearize_angle`, since the last
  linearization, or the stance set changed (walking), or a foot's estimated stiffness moved by
  more than `relinearize_soil`; the constraints (J, tau_g, the pyramids) are updated every tick;
- the soil per foot: the optional input `soil_estimate` (systems.soil.soil_estimate's layout, a
  SoilEstimator's) gives each foot's normal law and its pyramid's friction (a share of a
  coefficient measured by slipping, the prior's where it is only bounded); unconnected, every
  foot has the constructor's soil and params.friction.
The forces become leg torques by eq. 12 with the OSF gravity and Coriolis terms compensated:
    tau_leg = -J_c,leg^T f - tau_g,leg + C_leg.

Ports: inputs `state`, `soil_estimate` (60, optional); outputs `leg_torque` (12, N m, actuation order of the legs), `foot_forces`
(12, N, the commanded f), `status` ([solver status, solve time (ms), linearization count]).
State (Context, see MpcController): the held outputs, d_hat, the last measurement and drift, the
trunk pose it holds (p_ref, q_ref: measured at its first tick), and the model in use.
"""


import dataclasses

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RotationMatrix

from locosoil.models.robots.robot import LEG_NAMES, effort_limits, foot_frame_name, leg_velocity_indices
from locosoil.models.soils.terrains import SoilParameters
from locosoil.systems.control.mpc_controller import MpcController, MpcMemory, MpcModel
from locosoil.systems.control.leg_model import (N_FEET, NX, LegModel, friction_pyramid, least_norm_forces, torque_rows,
                                                trunk_response, WarmLegModel)
from locosoil.systems.control.linear_mpc import LinearMpc, MpcHorizon
from locosoil.systems.multibody.operational_space import CalcOperationalSpaceModel
from locosoil.systems.multibody.task_terms import CompiledTaskTerms
from locosoil.systems.sensing.terrain_view import gradient as ground_gradient
from locosoil.systems.sensing.terrain_view import height as ground_height
from locosoil.systems.soil.soil_estimate import ESTIMATE_SIZE, FromEstimate, foot_rows
from locosoil.systems.soil.soil_law import SoilLaw, normal_force_derivatives


@dataclasses.dataclass
class LegForceMpcParams:
    """Weights and limits; the same for every terrain."""

    horizon: MpcHorizon = dataclasses.field(default_factory=MpcHorizon)  # period, prediction, control
    q_position: float = 1e7  # 1/m^2, trunk position tracking
    q_orientation: float = 1e7  # 1/rad^2
    q_velocity: float = 1e4  # s^2/m^2 (1e3 left a slow roll oscillation on sand case 2)
    q_angular_velocity: float = 1e4  # s^2/rad^2
    r_rate: float = 1e-3  # 1/N^2, input rate (eq. 11)
    r_reference: float = 1e-4  # 1/N^2, towards the static least-norm forces
    friction: float = 0.6  # mu of the pyramid; below the soil's, for margin
    f_min: float = 10.0  # N, least normal force per foot
    f_max: float = 2000.0  # N
    max_sinkage: float = 0.05  # m
    observer_gain: float = 0.03  # fraction of the innovation taken each tick (0.3 excites a
    # slow roll oscillation that grows over ~3 s; 0.1 and 0.03 hold, measured on sand)
    relinearize_distance: float = 0.005  # m
    relinearize_angle: float = 0.01  # rad
    relinearize_soil: float = 0.1  # the `soil_estimate`'s K_N moved by more than this fraction
    # The QP's solver when the unconstrained minimizer breaks a constraint: "daqp" (the program's
    # QP less its fixed variables, by an active-set solver; the `fast` extra, else osqp), "osqp"
    # or "clarabel" (through Drake; the reference path, tests/test_dense_qp.py).
    solver: str = "daqp"


def trunk_pose(x, nq):
    """(p_WB, R_WB) from the plant state."""
    q = x[:nq]
    quat = Quaternion(q[0:4] / np.linalg.norm(q[0:4]))
    return q[4:7].copy(), RotationMatrix(quat)


def rotation_error(R_WB: RotationMatrix, R_ref: RotationMatrix) -> np.ndarray:
    """theta (rad): the rotation vector of R_WB R_ref^T, in world."""
    aa = (R_WB @ R_ref.inverse()).ToAngleAxis()
    return aa.axis() * aa.angle()


class LegForceMpc(MpcController):
    """See the module docstring.

    Args:
        plant: the finalized plant (an internal context is used for the OSF terms).
        params: LegForceMpcParams.
        soil: the soil the controller's model assumes (it may differ from the ground's).
        reference_depth: d_ref for the soil's lambda mapping (m).
        terrain: the ground's shape as the controller sees it (a HeightMap, terrain_view.py), or
            None: flat at z = 0. The feet's sinkage is taken below it.
        foot_radii: each foot's sphere (m, LEG_NAMES order; a robot spec's `foot.radius`): the
            foot frame is its centre and its lowest point meets the soil; None: point feet.

    The trunk pose it holds is the one measured at its first tick.
    """

    def __init__(self, plant, params: LegForceMpcParams, soil: SoilParameters, reference_depth: float,
                 terrain=None, foot_radii=None):
        super().__init__()
        self._plant = plant
        self._terrain = terrain
        self._radii = np.zeros(N_FEET) if foot_radii is None else np.asarray(foot_radii, float)
        self._params = params
        self._law = SoilLaw.FromParameters(soil, reference_depth)
        self._ctx = plant.CreateDefaultContext()
        self._half_weight = 0.5 * 9.81 * plant.CalcTotalMass(self._ctx)  # N
        self._nq, self._nv = plant.num_positions(), plant.num_velocities()
        self._T = params.horizon.period
        self._leg_v = leg_velocity_indices(plant)
        self._feet = [foot_frame_name(l) for l in LEG_NAMES]
        self._tree = CompiledTaskTerms(plant, self._feet)  # the OSF's terms in one compiled call (or None)
        self._tau_max = effort_limits(plant)[:12]  # N m, the legs' actuators come first
        fmin, fmax = params.f_min, params.f_max
        u_min = np.tile([-fmax, -fmax, fmin], N_FEET)
        u_max = np.tile([fmax, fmax, fmax], N_FEET)
        Q = np.concatenate([np.full(3, params.q_position), np.full(3, params.q_orientation),
                            np.full(3, params.q_angular_velocity), np.full(3, params.q_velocity),
                            np.zeros(N_FEET)])
        # Output order = state order: [p, theta, w, v, d]; theta/w and p/v as in the state.
        y_max = np.concatenate([np.full(12, np.inf), np.full(N_FEET, params.max_sinkage)])
        self._y_max = y_max
        self._n_general = N_FEET * (4 + 6)
        self._G_static = np.zeros((self._n_general, 3 * N_FEET))  # the friction pyramids' rows
        for i in range(N_FEET):
            self._G_static[10 * i:10 * i + 4, 3 * i:3 * i + 3] = friction_pyramid(params.friction)
        self._mpc = LinearMpc(
            NX, 3 * N_FEET, NX, params.horizon, Q=Q, R=params.r_rate, Ru=params.r_reference,
            u_min=u_min, u_max=u_max, y_max=y_max,
            G_u=np.zeros((self._n_general, 3 * N_FEET)), g_u=np.zeros(self._n_general), solver=params.solver,
        )
        self._mpc.Prepare()  # the QP's program built now, not in the first tick that needs it
        WarmLegModel()  # and the model's kernels loaded
        self._state_port = self.DeclareVectorInputPort("state", self._nq + self._nv)
        self._estimate_port = self.DeclareVectorInputPort("soil_estimate", ESTIMATE_SIZE)
        # Discrete state: held outputs, the estimator, the last measurement and drift, the
        # trunk pose held (position, quaternion).
        self._DeclarePackedState(dict(tau=12, f=12, status=3, d_hat=6, x_prev=NX, a0=6, p_ref=3, q_ref=4,
                                      started=1), self._T)
        for name, key in (("leg_torque", "tau"), ("foot_forces", "f"), ("status", "status")):
            self._DeclareHeldOutput(name, key)

    # ---- model ------------------------------------------------------------------------------
    def _Linearize(self, Psi, K, Bs, point) -> MpcModel:
        A, B, Bw = LegModel(Psi, K, Bs, self._T)
        Psi = np.array(Psi)
        Psi.setflags(write=False)
        return MpcModel(self._mpc.Condense(A, B, np.eye(NX)), np.array(Bw), np.array(point), (Psi, tuple(K), tuple(Bs)))

    def model_terms(self, context):
        """(Psi, soil K_i, soil B_i) of the model in use in `context` (the stability analysis
        rebuilds the model from them)."""
        model = self.memory(context).model
        if model is None:
            raise RuntimeError(f"{self.get_name()}: no model yet (simulate at least one tick)")
        Psi, K, Bs = model.terms
        return Psi, list(K), list(Bs)

    def _FootSoils(self, context):
        """(SoilLaw per foot, friction pyramid coefficient per foot): from the `soil_estimate`
        input where it is connected (systems.soil.soil_estimate.FromEstimate, the constructor's
        soil and params.friction its prior), else the constructor's for every foot."""
        if not self._estimate_port.HasValue(context):
            return [self._law] * N_FEET, [self._params.friction] * N_FEET
        rows = foot_rows(self._estimate_port.Eval(context))
        out = [FromEstimate(row, self._law, self._params.friction) for row in rows]
        # A law under which a stance foot of a trot (half the weight) would sink past half the
        # sinkage bound is not taken: the model would plan the foot against the bound, a stance
        # foot's force capped by it (a plastic soil's sinkage, tens of millimetres, is not the
        # elastic spring the model has); the prior stays.
        laws = [law if (self._half_weight / law.K_N) ** (1.0 / law.n) <= 0.5 * self._params.max_sinkage
                else self._law for law, _ in out]
        return laws, [o[1] for o in out]

    # ---- hooks (the walking controller overrides them) ----------------------------------------
    def _Stance(self, context) -> np.ndarray:
        """The feet in stance now (4 flags): all of them when standing."""
        return np.ones(N_FEET, bool)

    def _MoveBounds(self, context, stance):
        """Per-move input bounds (Nc x 12 each) or (None, None): the constructor's on every move."""
        return None, None

    def _ModelResponse(self, context, osf, tasks, stance, Psi):
        """Psi of the prediction model (6 x 12): the stance feet's response now (standing: all)."""
        return Psi

    def _Reference(self, context, xd, started):
        """(p_ref, R_ref, r): the trunk pose the state's errors are taken from (held: the pose
        measured at the first tick, kept in xd) and the output reference over the horizon (zero)."""
        S = self._slices
        p_ref = xd[S["p_ref"]]
        R_ref = RotationMatrix(Quaternion(xd[S["q_ref"]] / np.linalg.norm(xd[S["q_ref"]])))
        return p_ref, R_ref, np.zeros(NX)

    def TrunkResponse(self, osf, tasks, stance=None):
        """(Psi, a0): the trunk's acceleration [w_dot; v_dot] = Psi f + a0 under the leg torques
        tau_leg = -J^T f - tau_g,leg + C_leg (eq. 12), the arm compensating its own gravity and
        Coriolis terms, with the stance feet (`stance`, default all) held by the (stiff) soil:
        the contact-consistent dynamics M v_dot = S^T tau + J_c^T F_c - C - G,
        J_c v_dot = -Jdot_c v, solved through the contact-space inertia
        Lambda_c = (J_c M^-1 J_c^T)^-1. A swing foot's columns of Psi are zero."""
        stance = np.ones(len(tasks), bool) if stance is None else np.asarray(stance, bool)
        J = np.array([t.J for t in tasks])
        Jdot_v = np.array([t.Jdot_v for t in tasks])
        Psi, a0 = np.empty((6, 3 * N_FEET)), np.empty(6)
        trunk_response(osf.Minv, osf.C + osf.G, J, Jdot_v, stance, self._leg_v, Psi, a0)  # compiled (leg_model)
        return Psi, a0

    def _Tick(self, context):
        P = self._params
        x = self._state_port.Eval(context)
        xd = context.get_discrete_state(self._xd).CopyToVector()
        memory = self.memory(context)
        S = self._slices
        self._plant.SetPositionsAndVelocities(self._ctx, x)  # scratch: fully overwritten here
        p_WB, R_WB = trunk_pose(x, self._nq)
        started = xd[S["started"]][0] != 0.0
        if not started:
            xd[S["p_ref"]] = p_WB
            xd[S["q_ref"]] = R_WB.ToQuaternion().wxyz()
        p_ref, R_ref, r_traj = self._Reference(context, xd, started)
        stance = self._Stance(context)  # the feet the soil holds now (all, standing)
        osf = CalcOperationalSpaceModel(self._plant, self._ctx, frames=self._feet, task_inertias=False,
                                        tree=self._tree)
        tau_g = -osf.G
        tasks = [osf.task(name) for name in self._feet]
        Psi, a0 = self.TrunkResponse(osf, tasks, stance)
        laws, mu = self._FootSoils(context)
        r, d, K, Bs, J_leg, xy = [], [], [], [], [], []
        for i, name in enumerate(self._feet):
            task = osf.task(name)
            r.append(task.p_W - p_WB)
            xy.append(task.p_W[0:2])
            depth = ground_height(self._terrain, task.p_W[0], task.p_W[1]) - (task.p_W[2] - self._radii[i])
            di = max(depth, 0.0)
            d_dot = -task.v_W[2]
            d.append(depth)
            k, b = normal_force_derivatives(laws[i], max(di, 1e-7), max(d_dot, 1e-9))
            K.append(k)
            Bs.append(max(b, 1e-9))
            J_leg.append(task.J[:, self._leg_v[3 * i:3 * i + 3]])
        lin = np.concatenate([np.ravel(r), rotation_error(R_WB, RotationMatrix()), stance.astype(float),
                              np.log([law.K_N for law in laws])])
        model = memory.model
        linearizations = xd[S["status"]][2]
        if (model is None
                or np.max(np.abs(lin[:12] - model.point[:12])) > P.relinearize_distance
                or np.max(np.abs(lin[12:15] - model.point[12:15])) > P.relinearize_angle
                or np.any(lin[15:19] != model.point[15:19])  # a foot lifted or touched down
                or np.max(np.abs(lin[19:] - model.point[19:])) > np.log1p(P.relinearize_soil)):
            model = self._Linearize(self._ModelResponse(context, osf, tasks, stance, Psi), K, Bs, lin)
            linearizations += 1
        A, B, Bw = model.condensed.A, model.condensed.B, model.Bw
        # State.
        xm = np.concatenate([p_WB - p_ref, rotation_error(R_WB, R_ref), x[self._nq:self._nq + 3],
                             x[self._nq + 3:self._nq + 6], d])
        # Offset-free: the base's disturbance acceleration from the velocity innovation (the
        # prediction uses the last tick's drift a0 and estimate, kept in x_prev's companion).
        d_hat = xd[S["d_hat"]]
        if started:
            u_prev = xd[S["f"]]
            pred = A @ xd[S["x_prev"]] + B @ u_prev + Bw @ (xd[S["a0"]] + d_hat)
            d_hat = d_hat + P.observer_gain * (xm[6:12] - pred[6:12]) / self._T
        else:
            u_prev = None
        # The input reference: least-norm forces that hold the trunk still (Psi f + a0 + d = 0),
        # over the stance feet (Psi's swing columns are zero): Psi^T (Psi Psi^T)^-1 b, or the
        # pseudo-inverse's where two feet cannot give Psi full row rank.
        u_ref = least_norm_forces(Psi, -(a0 + d_hat), int(stance.sum()))  # compiled (leg_model)
        if u_prev is None:
            u_prev = u_ref
        # Constraints per move: friction pyramid and torque limits through J^T.
        # Per foot 10 rows: the friction pyramid (4, at the foot's friction: only its n column on flat
        # ground) and -tau_max <= -J^T f - tau_g <=
        # tau_max (6); the rows are rebuilt every tick.
        G = self._G_static.copy()
        for i in range(N_FEET):  # each foot's pyramid at its soil's friction, on a map in the ground's frame
            if self._terrain is None:
                G[10 * i:10 * i + 4, 3 * i + 2] = -mu[i]
            else:
                G[10 * i:10 * i + 4, 3 * i:3 * i + 3] = friction_pyramid(mu[i], ground_gradient(self._terrain, *xy[i]))
        g = np.zeros(self._n_general)
        torque_rows(np.array(J_leg), tau_g[self._leg_v], self._tau_max, G, g)  # compiled (leg_model)
        u_lo, u_hi = self._MoveBounds(context, stance)
        y_max = self._y_max.copy()  # the sinkage bound, or a foot's depth where it is deeper
        y_max[12:] = np.maximum(y_max[12:], d)
        sol = self._mpc.SolveWith(model.condensed, xm, r_traj, u_prev, w=Bw @ (a0 + d_hat), u_ref=u_ref,
                                  plan=memory.plan, G_u=G, g_u=g, fail=self._Failing(context), u_min=u_lo, u_max=u_hi,
                                  y_max=y_max)
        f = sol.u
        # Eq. 12 with the OSF terms compensated: tau_leg = -J^T f - tau_g,leg + C_leg.
        tau = np.zeros(12)
        for i in range(N_FEET):
            vi = self._leg_v[3 * i:3 * i + 3]
            tau[3 * i:3 * i + 3] = -J_leg[i].T @ f[3 * i:3 * i + 3] - tau_g[vi] + osf.C[vi]
        out = xd
        out[S["tau"]] = tau
        out[S["f"]] = f
        out[S["status"]] = [sol.status, 1e3 * sol.solve_time, linearizations]
        out[S["d_hat"]] = d_hat
        out[S["x_prev"]] = xm
        out[S["a0"]] = a0
        out[S["started"]] = 1.0
        return out, MpcMemory(model, sol.plan)
