"""SoilContactForce: the paper's deformable-terrain foot-ground reaction (Section II-B) as a
LeafSystem that feeds MultibodyPlant's `applied_spatial_force` input.

The law is `locosoil.systems.soil_law` (eq. 3 / eq. 4, the anchor spring-damper capped by
Coulomb friction); when the cap binds the foot slips and the anchor moves so that the spring
alone gives the capped force. The feet's kinematics are `locosoil.systems.leg_kinematics`.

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
applied. W, J M^-1 B and J M^-1 (tau_g - C v) (the mobility terms) are discrete state,
recomputed every `mobility_refresh_steps` steps (10: 5 ms) and at initialization; between
refreshes they lag the configuration by at most 5 ms, which only changes how closely the force
tracks the end-of-step law in motion (at rest they are exact, and so is the equilibrium). The
station refuses an explicit step beyond the bound (`explicit_step_bound`).

Ports:
- input `state` (plant state [q; v]) and `actuation` (the plant's actuation u, N m);
- output `spatial_forces`: list of ExternallyAppliedSpatialForce, one per foot, force at the
  foot point, world frame;
- output `contact_state`: per foot (LEG_NAMES order) [d (m), d_dot (m/s), f_x, f_y, f_z (N),
  p_WF_x, p_WF_y, p_WF_z (m)], 8 x 4 values; read it with `locosoil.systems.contact_state`;
- discrete state: group 0, per foot the anchor a_xy (m) and the slip accumulated (m), updated
  every step; group 1, the mobility terms [valid, W, J M^-1 B, J M^-1 (tau_g - C v)].
"""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce_
from pydrake.multibody.plant import ExternallyAppliedSpatialForce_
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import BasicVector, LeafSystem_, ValueProducer
from pydrake.systems.scalar_conversion import TemplateSystem
from scipy.linalg.lapack import dgesv

from locosoil.models.robot import LEG_NAMES, foot_frame_name
from locosoil.models.terrains import ParameterError
from locosoil.systems.autodiff_linalg import solve_generic, value_of
from locosoil.systems.contact_state import FIELDS_PER_FOOT
from locosoil.systems.leg_kinematics import LegChain, foot_kinematics
from locosoil.systems.soil_law import SoilLaw, cap_friction, normal_force, normal_force_derivatives

SCHEMES = ("implicit", "explicit")


class _Solution:
    """Per-step result shared by the outputs and the update (a cache entry's value); Python
    lists of scalars (float or AutoDiffXd), per foot: force (N, world), p_WF (m), v_WF (m/s),
    slipping."""

    def __init__(self, n_feet: int):
        self.force = [[0.0, 0.0, 0.0] for _ in range(n_feet)]
        self.p = [[0.0, 0.0, 0.0] for _ in range(n_feet)]
        self.u = [[0.0, 0.0, 0.0] for _ in range(n_feet)]
        self.slipping = [False] * n_feet

    def Clone(self):  # value type for AbstractValue
        c = _Solution(len(self.slipping))
        c.force = [list(f) for f in self.force]
        c.p = [list(f) for f in self.p]
        c.u = [list(f) for f in self.u]
        c.slipping = list(self.slipping)
        return c


MOBILITY_REFRESH_STEPS = 10  # the implicit scheme's mobility terms are recomputed every 10 steps


@TemplateSystem.define("SoilContactForce_", T_list=[float, AutoDiffXd])
def SoilContactForce_(T):
    class Impl(LeafSystem_[T]):
        """Foot-ground reaction of the deformable terrain; see the module docstring.

        Args:
            plant: the finalized MultibodyPlant with the locosoil robot (a model instance).
            law: the resolved SoilLaw.
            time_step: the plant's step h (s); the force is updated every h.
            scheme: "implicit" (backward Euler through the feet's mobility) or "explicit".
            mobility_refresh_steps: the implicit scheme's mobility terms (W = J M^-1 J^T, J M^-1 B
                and J M^-1 (tau_g - C v)) are discrete state, recomputed every this many steps (and
                at initialization); 0: no such state, they are computed from the current state at
                every evaluation (the exact scheme, which `Linearize` needs).

        Hot path: per step, the feet's kinematics and the law run in plain floats (`foot_kinematics`),
        the mobility is read from the discrete state, and one 12 x 12 LAPACK solve remains.

        Scalar types: float and AutoDiffXd (TemplateSystem). The AutoDiffXd instance runs the same
        law and kinematics on AutoDiffXd (pydrake.math's sin and cos), takes the mobility from an
        AutoDiffXd copy of the plant and solves by `solve_generic`; build it with
        mobility_refresh_steps=0 to linearize.
        """

        def _construct(self, plant, law: SoilLaw, time_step: float, scheme: str = "implicit",
                       mobility_refresh_steps: int = MOBILITY_REFRESH_STEPS, fixed_anchors=None,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            if scheme not in SCHEMES:
                raise ParameterError(f"soil_scheme = {scheme!r} is unknown: allowed {', '.join(SCHEMES)}")
            if not (time_step > 0.0 and math.isfinite(time_step)):
                raise ParameterError(f"time_step = {time_step!r} is out of range: allowed a finite value > 0 (s)")
            self._plant = plant
            self._law = law
            self._h = float(time_step)
            self._implicit = scheme == "implicit"
            self._scheme = scheme
            self._refresh_arg = int(mobility_refresh_steps)
            self._refresh = max(1, int(mobility_refresh_steps))
            self._stateful_mobility = self._implicit and self._refresh_arg > 0
            # Fixed anchors (12: [a_x, a_y, slip] per foot) replace the anchor state: the feet
            # stick (no slip, no lift-off), and the system is stateless, as a linearization about
            # a standing equilibrium needs (Linearize takes one discrete state group: the plant's).
            self._fixed_anchors = None if fixed_anchors is None else [float(a) for a in fixed_anchors]
            if self._fixed_anchors is not None and self._stateful_mobility:
                raise ValueError("fixed_anchors needs mobility_refresh_steps=0 (a stateless soil)")
            self._float = T == float
            self._ctx = plant.CreateDefaultContext()
            if self._float:
                self._sin, self._cos = math.sin, math.cos
            else:
                from pydrake.math import cos, sin

                self._sin, self._cos = sin, cos
                self._plant_T = plant.ToAutoDiffXd()
                self._ctx_T = self._plant_T.CreateDefaultContext()
                self._feet_T = [self._plant_T.GetFrameByName(foot_frame_name(leg)) for leg in LEG_NAMES]
            self._world = plant.world_frame()
            self._feet = [plant.GetFrameByName(foot_frame_name(leg)) for leg in LEG_NAMES]
            self._chains = [LegChain(plant, leg) for leg in LEG_NAMES]
            self._bodies = [f.body().index() for f in self._feet]
            self._p_BF = [f.GetFixedPoseInBodyFrame().translation() for f in self._feet]
            self._B = plant.MakeActuationMatrix()
            self._nq, self._nv = plant.num_positions(), plant.num_velocities()
            self._na = plant.num_actuators()
            n = len(self._feet)
            self._zero3 = np.zeros(3) if self._float else np.array([AutoDiffXd(0.0)] * 3, dtype=object)
            self._eye = np.eye(3 * len(self._feet))

            self._state_port = self.DeclareVectorInputPort("state", self._nq + self._nv)
            self._actuation_port = self.DeclareVectorInputPort("actuation", self._na)
            if self._fixed_anchors is None:
                self._anchor_index = self.DeclareDiscreteState(3 * n)  # [a_x, a_y, slip] per foot
            # Mobility: [valid, W (3n x 3n), J M^-1 B (3n x na), J M^-1 (tau_g - C v) (3n)], row-major.
            m = 3 * n
            self._mob_slices = (slice(1, 1 + m * m), slice(1 + m * m, 1 + m * m + m * self._na),
                                slice(1 + m * m + m * self._na, 1 + m * m + m * self._na + m))
            if self._stateful_mobility:
                self._mobility_index = self.DeclareDiscreteState(1 + m * m + m * self._na + m)
            if self._fixed_anchors is None:
                self.DeclarePeriodicDiscreteUpdateEvent(self._h, 0.0, self._UpdateAnchors)
                self.DeclareInitializationDiscreteUpdateEvent(self._InitializeAnchors)
            self._solution = self.DeclareCacheEntry(
                description="soil solution",
                value_producer=ValueProducer(
                    allocate=lambda: AbstractValue.Make(_Solution(n)), calc=self._CalcSolution
                ),
                prerequisites_of_calc={self.all_input_ports_ticket(), self.all_state_ticket()},
            )
            forces = [ExternallyAppliedSpatialForce_[T]() for _ in range(n)]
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
                "contact_state", FIELDS_PER_FOOT * n, self._CalcContactState, prerequisites_of_calc={self._solution.ticket()}
            )

        @property
        def law(self) -> SoilLaw:
            return self._law

        @property
        def time_step(self) -> float:
            return self._h

        def anchors(self, context) -> np.ndarray:
            """[a_x, a_y, slip] per foot (12), from the state or the fixed anchors."""
            if self._fixed_anchors is not None:
                return np.array(self._fixed_anchors)
            return np.array(context.get_discrete_state(self._anchor_index).get_value())

        def foot_effective_masses(self, plant_context) -> np.ndarray:
            """Effective masses (kg), 4 x 3: 1 / W_kk of each foot (LEG_NAMES order) along world x, y, z,
            at the plant context's configuration. The explicit bound uses the smallest."""
            J = self._FeetJacobian(plant_context)
            M = self._plant.CalcMassMatrix(plant_context)
            W = J @ np.linalg.solve(M, J.T)
            return (1.0 / np.diag(W)).reshape(-1, 3)

        def _FeetJacobian(self, ctx):
            return np.vstack([
                self._plant.CalcJacobianTranslationalVelocity(
                    ctx, JacobianWrtVariable.kV, f, np.zeros(3), self._world, self._world)
                for f in self._feet
            ])

        # ---- mobility (implicit scheme) -----------------------------------------------------------
        def _CalcMobility(self, x):
            """[1, W, J M^-1 B, J M^-1 (tau_g - C v)] flattened, at plant state x."""
            if not self._float:
                return self._CalcMobilityAutoDiff(x)
            ctx = self._ctx
            self._plant.SetPositionsAndVelocities(ctx, x)
            J = self._FeetJacobian(ctx)
            M = self._plant.CalcMassMatrix(ctx)
            r0 = self._plant.CalcGravityGeneralizedForces(ctx) - self._plant.CalcBiasTerm(ctx)
            sol = np.linalg.solve(M, np.column_stack((J.T, self._B, r0)))
            m = J.shape[0]
            JS = J @ sol
            return np.concatenate([[1.0], JS[:, :m].ravel(), JS[:, m:m + self._na].ravel(), JS[:, -1]])

        def _CalcMobilityAutoDiff(self, x):
            plant, ctx = self._plant_T, self._ctx_T
            plant.SetPositionsAndVelocities(ctx, x)
            world = plant.world_frame()
            zero = np.array([AutoDiffXd(0.0)] * 3, dtype=object)
            J = np.vstack([plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, f, zero, world, world)
                           for f in self._feet_T])
            M = plant.CalcMassMatrix(ctx)
            r0 = plant.CalcGravityGeneralizedForces(ctx) - plant.CalcBiasTerm(ctx)
            sol = solve_generic(M, np.column_stack((J.T, self._B.astype(object), r0)))
            m = J.shape[0]
            JS = J.dot(sol)
            return np.concatenate([[AutoDiffXd(1.0)], JS[:, :m].ravel(), JS[:, m:m + self._na].ravel(), JS[:, -1]])

        def _Mobility(self, context, x):
            if self._stateful_mobility:
                mob = context.get_discrete_state(self._mobility_index).get_value()
                if value_of(mob[0]) != 1.0:  # not initialized (a context used without Simulator.Initialize)
                    mob = self._CalcMobility(x)
            else:
                mob = self._CalcMobility(x)
            m = 3 * len(self._feet)
            a, b, c = self._mob_slices
            return mob[a].reshape(m, m), mob[b].reshape(m, self._na), mob[c]

        # ---- the per-step solve -----------------------------------------------------------------
        def _CalcSolution(self, context, abstract):
            sol = abstract.get_mutable_value()
            law, h = self._law, self._h
            x_np = self._state_port.Eval(context)
            x = x_np.tolist()
            if self._fixed_anchors is not None:
                anchors = self._fixed_anchors
            else:
                anchors = context.get_discrete_state(self._anchor_index).get_value().tolist()
            P, U = foot_kinematics(self._chains, x, self._nq, self._sin, self._cos)
            sol.p, sol.u = P, U
            n = len(P)
            contact = [i for i in range(n) if P[i][2] < 0.0]
            sol.force = [[0.0, 0.0, 0.0] for _ in range(n)]
            sol.slipping = [False] * n
            if not contact:
                return
            # Per foot in contact: the explicit law F0, G = h dF/dp + dF/du and dF/du (diagonal), and
            # the right side's F0 - G_u u, all flat over (foot, axis).
            KH, BH, mu = law.K_H, law.B_H, law.mu
            gh = -h * KH - BH
            F0, G, rhs = [], [], []
            for i in contact:
                p, u = P[i], U[i]
                d, d_dot = -p[2], -u[2]
                k, b = normal_force_derivatives(law, d, d_dot)
                fx = -KH * (p[0] - anchors[3 * i]) - BH * u[0]
                fy = -KH * (p[1] - anchors[3 * i + 1]) - BH * u[1]
                fz = normal_force(law, d, d_dot)
                F0 += (fx, fy, fz)
                G += (gh, gh, -h * k - b)
                rhs += (fx + BH * u[0], fy + BH * u[1], fz + b * u[2])  # F0 - G_u u (G_u = -B)
            if self._implicit:
                W_all, JMinvB, r0 = self._Mobility(context, x_np)
                # The feet's velocity at the end of the step without soil forces, flat over feet.
                act = self._actuation_port.Eval(context)
                u_free = (np.array(U, dtype=float if self._float else object).ravel()
                          + h * (JMinvB.dot(act) + r0)).tolist()
                active = list(contact)
                while active:
                    idx = [contact.index(i) for i in active]
                    g = [G[3 * j + k] for j in idx for k in range(3)]
                    b_vec = np.array([rhs[3 * j + k] + G[3 * j + k] * u_free[3 * i + k]
                                      for j, i in zip(idx, active) for k in range(3)],
                                     dtype=float if self._float else object)
                    if len(active) == n:
                        W = W_all
                    else:
                        rows = [3 * i + k for i in active for k in range(3)]
                        W = W_all[np.ix_(rows, rows)]
                    A = self._eye[:len(g), :len(g)] - h * np.array(g, dtype=b_vec.dtype)[:, None] * W
                    if self._float:
                        lu, piv, f, info = dgesv(A, b_vec)  # LAPACK directly: ~3 us less than np.linalg
                        if info != 0:  # singular (cannot happen for W >= 0 and g < 0): the explicit law
                            f = np.array([F0[3 * j + k] for j in idx for k in range(3)])
                    else:
                        f = solve_generic(A, b_vec)
                    f = f.tolist()
                    released = [i for j, i in enumerate(active) if f[3 * j + 2] < 0.0]
                    if not released:
                        for j, i in enumerate(active):
                            sol.force[i] = f[3 * j:3 * j + 3]
                        break
                    active = [i for i in active if i not in released]
            else:
                active = contact
                for j, i in enumerate(contact):
                    sol.force[i] = F0[3 * j:3 * j + 3]
            for i in active:
                fx, fy, fz = sol.force[i]
                fz = max(fz, 0.0)
                fx, fy, slipping = cap_friction(mu * fz, fx, fy)
                sol.force[i] = [fx, fy, fz]
                sol.slipping[i] = slipping

        def _CalcSpatialForces(self, context, output):
            sol = self._solution.Eval(context)
            for i, f in enumerate(self._forces):
                force = sol.force[i] if self._float else np.array(sol.force[i], dtype=object)
                f.F_Bq_W = SpatialForce_[T](self._zero3, force)
            output.set_value(self._forces)

        def _CalcContactState(self, context, output: BasicVector):
            sol = self._solution.Eval(context)
            y = []
            for i in range(len(self._feet)):
                p, u = sol.p[i], sol.u[i]
                y += [-p[2], -u[2], *sol.force[i], *p]
            output.SetFromVector(y if self._float else np.array(y, dtype=object))

        # ---- anchors and mobility ---------------------------------------------------------------
        def _InitializeAnchors(self, context, discrete_state):
            sol = self._solution.Eval(context)
            a = discrete_state.get_mutable_vector(self._anchor_index)
            for i in range(len(self._feet)):
                a.SetAtIndex(3 * i, sol.p[i][0])
                a.SetAtIndex(3 * i + 1, sol.p[i][1])
                a.SetAtIndex(3 * i + 2, 0.0 * sol.p[i][0])
            if self._stateful_mobility:
                discrete_state.get_mutable_vector(self._mobility_index).SetFromVector(
                    self._CalcMobility(self._state_port.Eval(context)))

        def _UpdateAnchors(self, context, discrete_state):
            # Drake hands the update a copy of the current discrete state: only changes are written.
            sol = self._solution.Eval(context)
            P, slipping = sol.p, sol.slipping
            moved = [i for i in range(len(P)) if P[i][2] >= 0.0 or slipping[i]]
            if moved:
                old = context.get_discrete_state(self._anchor_index).get_value()
                a = discrete_state.get_mutable_vector(self._anchor_index)
                for i in moved:
                    p = P[i]
                    if p[2] >= 0.0:  # airborne: the anchor follows the foot, ready for touchdown
                        a.SetAtIndex(3 * i, p[0])
                        a.SetAtIndex(3 * i + 1, p[1])
                    else:  # slipping: the spring alone gives the capped force
                        fx, fy = sol.force[i][0], sol.force[i][1]
                        nx, ny = p[0] + fx / self._law.K_H, p[1] + fy / self._law.K_H
                        dx, dy = nx - old[3 * i], ny - old[3 * i + 1]
                        a.SetAtIndex(3 * i + 2, old[3 * i + 2] + (dx * dx + dy * dy) ** 0.5)
                        a.SetAtIndex(3 * i, nx)
                        a.SetAtIndex(3 * i + 1, ny)
            if self._stateful_mobility and round(value_of(context.get_time()) / self._h) % self._refresh == 0:
                discrete_state.get_mutable_vector(self._mobility_index).SetFromVector(
                    self._CalcMobility(self._state_port.Eval(context)))

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._plant, other._law, other._h, other._scheme, other._refresh_arg,
                            other._fixed_anchors, converter=converter)

    return Impl


SoilContactForce = SoilContactForce_[None]  # the float instantiation
