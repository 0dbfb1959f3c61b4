"""SoilContactForce: the paper's deformable-terrain foot-ground reaction (Section II-B) as a
LeafSystem that feeds MultibodyPlant's `applied_spatial_force` input.

The law, per foot, with d = -p_WF_z the penetration (m, ground plane z = 0) and d_dot its rate:
- out of contact (d <= 0): no force in any direction;
- normal (up): f_z = K_N d + B_N d_dot (eq. 3, linear) or f_z = K_N d^n + lambda d^n d_dot
  (eq. 4, nonlinear); the damper acts only while penetrating (d_dot > 0); withdrawing, the
  spring alone acts until the foot is out; the ground never pulls (f_z >= 0);
- horizontal: f_H = -K_H (p_WF_xy - a_xy) - B_H v_WF_xy from the anchor a where the foot
  touched down, capped by Coulomb friction |f_H| <= mu f_z; when the cap binds the foot slips
  and the anchor moves so that the spring alone gives the capped force.

Time stepping. The plant holds an applied force constant over its step h. Computed from the
state at the start of the step (scheme "explicit"), a spring-damper on the foot's effective mass
m is stable only while K h^2 / m + 2 B h / m < 4; at h = 0.5 ms that fails for compact clay,
sand, gravel and concrete (m ~ 0.6 kg). Scheme "implicit" (the default) makes the force a
backward-Euler one: it is the law evaluated at the end of the step, linearized,
    f = F(p+, u+),   u+ = u_free+ + h W f,   p+ = p + h u+,
where W = J M^-1 J^T is the feet's operational-space mobility (12 x 12 over the feet in
contact, all couplings through the trunk included), and u_free+ = J (v + h M^-1 (B u + tau_g
- C v)) the feet's velocity at the end of the step without soil forces: exactly what the
discrete plant will do (it is explicit in all non-contact forces). The one linear solve,
(I - h G W) f = F0 - G_u u + G u_free+ with G = h dF/dp + dF/du, is exact at static
equilibrium (sinkage = load / K_N) and unconditionally stable for the linear law; feet whose
normal force comes out negative are released and the rest re-solved; the friction cap is then
applied. The station refuses an explicit step beyond the bound (`explicit_step_bound`).

Ports:
- input `state` (plant state [q; v]) and `actuation` (the plant's actuation u, N m);
- output `spatial_forces`: list of ExternallyAppliedSpatialForce, one per foot, force at the
  foot point, world frame;
- output `contact_state`: per foot (LEG_NAMES order) [d (m), d_dot (m/s), f_x, f_y, f_z (N),
  p_WF_x, p_WF_y, p_WF_z (m)], 8 x 4 values;
- discrete state: per foot the anchor a_xy (m) and the slip accumulated (m), updated every step.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from locosoil.models.robot import LEG_NAMES, foot_frame_name
from locosoil.models.terrains import ParameterError, SoilParameters

SCHEMES = ("implicit", "explicit")
CONTACT_STATE_FIELDS = ("d", "d_dot", "f_x", "f_y", "f_z", "p_x", "p_y", "p_z")


@dataclasses.dataclass(frozen=True)
class SoilLaw:
    """The law's constants, resolved to plain floats (see locosoil.models.terrains)."""

    K_N: float  # N/m^n
    damping: float  # N s/m (linear, B_N) or N s/m^(n+1) (nonlinear, lambda)
    n: float  # exponent of d
    nonlinear: bool  # eq. 4 if True, eq. 3 if False
    K_H: float  # N/m
    B_H: float  # N s/m
    mu: float  # friction coefficient

    @staticmethod
    def FromParameters(soil: SoilParameters, reference_depth: float) -> "SoilLaw":
        nonlinear = soil.law == "nonlinear"
        damping = soil.resolved_lambda(reference_depth) if nonlinear else soil.B_N
        return SoilLaw(soil.K_N, damping, soil.n, nonlinear, soil.K_H, soil.B_H, soil.friction)


def normal_force(law: SoilLaw, d: float, d_dot: float) -> float:
    """f_z (N, up) at penetration d (m) and rate d_dot (m/s): eq. 3 / eq. 4 with the paper's
    three conditions."""
    if d <= 0.0:
        return 0.0
    dn = d if law.n == 1.0 else d**law.n
    spring = law.K_N * dn
    if d_dot <= 0.0:  # withdrawing: spring only
        return spring
    b = law.damping * dn if law.nonlinear else law.damping
    return spring + b * d_dot  # both terms >= 0 here


def normal_force_derivatives(law: SoilLaw, d: float, d_dot: float) -> tuple:
    """(df_z/dd, df_z/dd_dot) of `normal_force`, for d > 0. n < 1 is evaluated at d >= 1 um."""
    dd = max(d, 1e-6)
    if law.n == 1.0:
        dn, ddn = d, 1.0
    else:
        dn, ddn = d**law.n, law.n * dd ** (law.n - 1.0)
    k = law.K_N * ddn
    if d_dot <= 0.0:
        return k, 0.0
    if law.nonlinear:
        return k + law.damping * ddn * d_dot, law.damping * dn
    return k, law.damping


def horizontal_force(law: SoilLaw, f_z: float, dx: float, dy: float, vx: float, vy: float):
    """(f_x, f_y, slipping) from the anchor offset (dx, dy) = p - a (m) and velocity (m/s),
    capped at mu f_z."""
    fx = -law.K_H * dx - law.B_H * vx
    fy = -law.K_H * dy - law.B_H * vy
    return cap_friction(law.mu * f_z, fx, fy)


def cap_friction(cap: float, fx: float, fy: float):
    """(f_x, f_y, slipping): the horizontal force scaled onto the friction circle of radius cap."""
    norm = math.hypot(fx, fy)
    if norm <= cap:
        return fx, fy, False
    s = cap / norm if norm > 0.0 else 0.0
    return fx * s, fy * s, True


def explicit_step_bound(law: SoilLaw, effective_mass: float) -> float:
    """Largest h (s) for which the explicit spring-damper on `effective_mass` (kg) is stable:
    K h^2 / m + 2 B h / m < 4, for the normal and the horizontal pair, whichever is smaller."""
    out = math.inf
    for K, B in ((law.K_N, law.damping if not law.nonlinear else 0.0), (law.K_H, law.B_H)):
        # K h^2 + 2 B h - 4 m = 0
        h = (-2.0 * B + math.sqrt(4.0 * B * B + 16.0 * K * effective_mass)) / (2.0 * K)
        out = min(out, h)
    return out


class _Solution:
    """Per-step result shared by the outputs and the update (a cache entry's value)."""

    def __init__(self, n_feet: int):
        self.force = np.zeros((n_feet, 3))  # N, world frame
        self.p = np.zeros((n_feet, 3))  # m, p_WF
        self.u = np.zeros((n_feet, 3))  # m/s, v_WF
        self.slipping = [False] * n_feet

    def Clone(self):  # value type for AbstractValue
        c = _Solution(len(self.slipping))
        c.force, c.p, c.u, c.slipping = self.force.copy(), self.p.copy(), self.u.copy(), list(self.slipping)
        return c


class SoilContactForce(LeafSystem):
    """Foot-ground reaction of the deformable terrain; see the module docstring.

    Args:
        plant: the finalized MultibodyPlant with the locosoil robot (a model instance).
        law: the resolved SoilLaw.
        time_step: the plant's step h (s); the force is updated every h.
        scheme: "implicit" (backward Euler through the feet's mobility) or "explicit".
    """

    def __init__(self, plant, law: SoilLaw, time_step: float, scheme: str = "implicit"):
        super().__init__()
        if scheme not in SCHEMES:
            raise ParameterError(f"soil_scheme = {scheme!r} is unknown: allowed {', '.join(SCHEMES)}")
        if not (time_step > 0.0 and math.isfinite(time_step)):
            raise ParameterError(f"time_step = {time_step!r} is out of range: allowed a finite value > 0 (s)")
        self._plant = plant
        self._law = law
        self._h = float(time_step)
        self._implicit = scheme == "implicit"
        self._ctx = plant.CreateDefaultContext()
        self._world = plant.world_frame()
        self._feet = [plant.GetFrameByName(foot_frame_name(leg)) for leg in LEG_NAMES]
        self._bodies = [f.body().index() for f in self._feet]
        self._p_BF = [f.GetFixedPoseInBodyFrame().translation() for f in self._feet]
        self._B = plant.MakeActuationMatrix()
        self._nq, self._nv = plant.num_positions(), plant.num_velocities()
        n = len(self._feet)

        self._state_port = self.DeclareVectorInputPort("state", self._nq + self._nv)
        self._actuation_port = self.DeclareVectorInputPort("actuation", plant.num_actuators())
        self._anchor_index = self.DeclareDiscreteState(3 * n)  # [a_x, a_y, slip] per foot
        self.DeclarePeriodicDiscreteUpdateEvent(self._h, 0.0, self._UpdateAnchors)
        self.DeclareInitializationDiscreteUpdateEvent(self._InitializeAnchors)
        self._solution = self.DeclareCacheEntry(
            description="soil solution",
            value_producer=ValueProducer(
                allocate=lambda: AbstractValue.Make(_Solution(n)), calc=self._CalcSolution
            ),
            prerequisites_of_calc={self.all_input_ports_ticket(), self.all_state_ticket()},
        )
        forces = [ExternallyAppliedSpatialForce() for _ in range(n)]
        for f, body, p in zip(forces, self._bodies, self._p_BF):
            f.body_index = body
            f.p_BoBq_B = p
        self._forces = forces
        self.DeclareAbstractOutputPort(
            "spatial_forces",
            lambda: AbstractValue.Make(list(forces)),
            self._CalcSpatialForces,
            prerequisites_of_calc={self._solution.ticket()},
        )
        self.DeclareVectorOutputPort(
            "contact_state", 8 * n, self._CalcContactState, prerequisites_of_calc={self._solution.ticket()}
        )

    @property
    def law(self) -> SoilLaw:
        return self._law

    @property
    def time_step(self) -> float:
        return self._h

    def foot_effective_masses(self, plant_context) -> np.ndarray:
        """Effective masses (kg), 4 x 3: 1 / W_kk of each foot (LEG_NAMES order) along world x, y, z,
        at the plant context's configuration. The explicit bound uses the smallest."""
        J = np.vstack([self._FootJacobian(plant_context, i) for i in range(len(self._feet))])
        M = self._plant.CalcMassMatrix(plant_context)
        W = J @ np.linalg.solve(M, J.T)
        return (1.0 / np.diag(W)).reshape(-1, 3)

    def _FootJacobian(self, ctx, i):
        return self._plant.CalcJacobianTranslationalVelocity(
            ctx, JacobianWrtVariable.kV, self._feet[i], np.zeros(3), self._world, self._world
        )

    # ---- the per-step solve -----------------------------------------------------------------
    def _CalcSolution(self, context, abstract):
        sol = abstract.get_mutable_value()
        law, h = self._law, self._h
        x = self._state_port.Eval(context)
        anchors = context.get_discrete_state(self._anchor_index).get_value()
        ctx = self._ctx
        self._plant.SetPositionsAndVelocities(ctx, x)
        v = x[self._nq:]
        n = len(self._feet)
        contact = []
        for i, frame in enumerate(self._feet):
            p = self._plant.CalcPointsPositions(ctx, frame, np.zeros(3), self._world)[:, 0]
            sol.p[i] = p
            if -p[2] > 0.0:
                contact.append(i)
        sol.force[:] = 0.0
        sol.slipping = [False] * n
        if not contact:
            for i in range(n):
                sol.u[i] = self._FootJacobian(ctx, i) @ v
            return
        J = {i: self._FootJacobian(ctx, i) for i in range(n)}
        for i in range(n):
            sol.u[i] = J[i] @ v
        # Explicit law F0 and its derivatives G_p (d/dp), G_u (d/du), diagonal per foot.
        F0, Gp, Gu = {}, {}, {}
        for i in contact:
            p, u = sol.p[i], sol.u[i]
            d, d_dot = -p[2], -u[2]
            fz = normal_force(law, d, d_dot)
            dx, dy = p[0] - anchors[3 * i], p[1] - anchors[3 * i + 1]
            fx = -law.K_H * dx - law.B_H * u[0]
            fy = -law.K_H * dy - law.B_H * u[1]
            F0[i] = np.array([fx, fy, fz])
            k, b = normal_force_derivatives(law, d, d_dot)
            Gp[i] = np.array([-law.K_H, -law.K_H, -k])
            Gu[i] = np.array([-law.B_H, -law.B_H, -b])
        active = list(contact)
        if self._implicit:
            M = self._plant.CalcMassMatrix(ctx)
            rhs = self._B @ self._actuation_port.Eval(context) + self._plant.CalcGravityGeneralizedForces(
                ctx
            ) - self._plant.CalcBiasTerm(ctx)
            Jc = np.vstack([J[i] for i in contact])
            sol_M = np.linalg.solve(M, np.column_stack((Jc.T, rhs)))
            W_all = Jc @ sol_M[:, :-1]  # m/(N s^2): mobility of the contact feet
            u_free_all = Jc @ (v + h * sol_M[:, -1])  # m/s
            while active:
                rows = [3 * contact.index(i) + k for i in active for k in range(3)]
                W = W_all[np.ix_(rows, rows)]
                G = np.concatenate([h * Gp[i] + Gu[i] for i in active])
                b_vec = np.concatenate(
                    [F0[i] - Gu[i] * sol.u[i] for i in active]
                ) + G * u_free_all[rows]
                A = np.eye(len(rows)) - h * G[:, None] * W
                f = np.linalg.solve(A, b_vec).reshape(-1, 3)
                released = [i for i, fi in zip(active, f) if fi[2] < 0.0]
                if not released:
                    for i, fi in zip(active, f):
                        sol.force[i] = fi
                    break
                active = [i for i in active if i not in released]
        else:
            for i in contact:
                sol.force[i] = F0[i]
        for i in active:
            fx, fy, slipping = cap_friction(law.mu * max(sol.force[i, 2], 0.0), sol.force[i, 0], sol.force[i, 1])
            sol.force[i, 0], sol.force[i, 1] = fx, fy
            sol.force[i, 2] = max(sol.force[i, 2], 0.0)
            sol.slipping[i] = slipping

    def _CalcSpatialForces(self, context, output):
        sol = self._solution.Eval(context)
        for i, f in enumerate(self._forces):
            f.F_Bq_W = SpatialForce(np.zeros(3), sol.force[i])
        output.set_value(self._forces)

    def _CalcContactState(self, context, output: BasicVector):
        sol = self._solution.Eval(context)
        y = output.get_mutable_value()
        for i in range(len(self._feet)):
            y[8 * i + 0] = -sol.p[i, 2]
            y[8 * i + 1] = -sol.u[i, 2]
            y[8 * i + 2: 8 * i + 5] = sol.force[i]
            y[8 * i + 5: 8 * i + 8] = sol.p[i]

    # ---- anchors ----------------------------------------------------------------------------
    def _InitializeAnchors(self, context, discrete_state):
        sol = self._solution.Eval(context)
        a = discrete_state.get_mutable_vector(self._anchor_index).get_mutable_value()
        for i in range(len(self._feet)):
            a[3 * i: 3 * i + 2] = sol.p[i, :2]
            a[3 * i + 2] = 0.0

    def _UpdateAnchors(self, context, discrete_state):
        sol = self._solution.Eval(context)
        old = context.get_discrete_state(self._anchor_index).get_value()
        a = discrete_state.get_mutable_vector(self._anchor_index).get_mutable_value()
        for i in range(len(self._feet)):
            p = sol.p[i]
            if -p[2] <= 0.0:  # airborne: the anchor follows the foot, ready for touchdown
                a[3 * i: 3 * i + 2] = p[:2]
                a[3 * i + 2] = old[3 * i + 2]
            elif sol.slipping[i]:  # the spring alone gives the capped force
                new = p[:2] + sol.force[i, :2] / self._law.K_H
                a[3 * i + 2] = old[3 * i + 2] + math.hypot(new[0] - old[3 * i], new[1] - old[3 * i + 1])
                a[3 * i: 3 * i + 2] = new
