"""SoilContactForce: the paper's deformable-terrain foot-ground reaction (Section II-B) as a
LeafSystem that feeds MultibodyPlant's `applied_generalized_force` input. The law is
`systems.soil.soil_law` (eq. 3 / 4, the anchor spring-damper capped by Coulomb friction; a capped
foot slips, its anchor following so that the spring alone gives the cap).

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
applied. Eq. 4 is not linear in d: its step takes Newton passes, each linearizing the law where
the last one ended, until two agree to 1e-9 of the force, with the friction cap inside the solve
for feet beyond their cone (soil_kernel.newton_row, cap_in_solve; a single pass missed the law by
a median 2.3 % and up to 282 % on landing feet, tests/test_soil_newton.py).

W, J M^-1 B and J M^-1 (tau_g - C v) (the mobility terms; compiled from the plant's tree,
systems/multibody/floating_tree.py: 18 us, against 140 us through Drake from Python) are discrete
state, recomputed every `mobility_refresh_steps` steps (10: 5 ms), at initialization, and in any
step in which a foot has entered or left the soil since, or whose solve releases a foot in the
soil; that step is re-solved on the fresh terms (measured: on 5 ms-old terms a landing foot on
sand was released and sank 20 mm unloaded for 40 ms, then kicked out at 59 kN; a turn on gravel
diverged). Otherwise they lag by at most 5 ms, which changes only how closely the force tracks the
end-of-step law in motion (at rest they are exact): on a trot on sand with eq. 4 the applied force
is off the law at the step's end by 4.6-8.6 N rms (every step's terms: 2.6-3.7 N), enough to move
a fit of the exponent by 0.03 on the front feet. The station refuses an explicit step beyond
the bound (`explicit_step_bound`).

Two evaluation paths, the same law:
- the kernel (`systems.soil.soil_kernel`, numba-compiled with the `fast` extra): the float system
  with anchor state. The step's solution is a cache entry of the state, the inputs and the time:
  the plant's step at t reads `generalized_forces` (tau = sum_i J_i^T f_i) from it, computed from
  the state at t, and the soil's own discrete update at t (the same instant, the same context)
  writes the anchors, the entries and (on refresh) the mobility from the same entry: one solve a
  step. (It was a periodic unrestricted update: measured in pydrake 1.51, an empty one costs ~60 k
  instructions a step more than an empty discrete update, and more with more state beside it.)
- the reference (plain Python lists, also on AutoDiffXd): every other instantiation (fixed
  anchors, the AutoDiffXd system `Linearize` converts to), outputs from the current state.

Ports:
- input `state` (plant state [q; v]) and `actuation` (the plant's actuation u, N m);
- output `generalized_forces` (nv): the feet's forces as generalized forces, for the plant's
  `applied_generalized_force` input (what the station connects);
- output `spatial_forces`: list of ExternallyAppliedSpatialForce, one per foot, force at the
  foot point, world frame (the same forces, for users; computed when evaluated);
- output `contact_state`: per foot (LEG_NAMES order) [d (m), d_dot (m/s), f_x, f_y, f_z (N),
  p_WF_x, p_WF_y, p_WF_z (m)], 8 x 4 values; read it with `locosoil.systems.soil.contact_state`;
- discrete state: group 0, per foot the anchor a_xy (m) and the slip accumulated (m), updated
  every step; group 1, the mobility terms [valid, W, J M^-1 B, J M^-1 (tau_g - C v), the feet in
  the soil then]; group 2 (kernel path), per foot the law row of the soil it entered (-1: out of
  the soil): a foot keeps that soil while it stays in, across a patch's edge
  (`ground_frames.keep_entry_soil`).
"""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce_
from pydrake.multibody.plant import ExternallyAppliedSpatialForce_
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import BasicVector, LeafSystem_, ValueProducer
from pydrake.systems.scalar_conversion import TemplateSystem

from locosoil.models.robots.robot import LEG_NAMES, foot_frame_name
from locosoil.models.errors import ParameterError
from locosoil.systems.multibody.autodiff_linalg import value_of
from locosoil.systems.multibody.tree_model import FeetMobility
from locosoil.systems.soil.contact_state import FIELDS_PER_FOOT
from locosoil.systems.multibody.leg_kinematics import LegChain, foot_kinematics
from locosoil.systems.multibody.serial_leg import RobotLegs, SerialChainArrays, serial_foot_kinematics
from locosoil.systems.soil.ground_frames import KernelGround, contact_frames, touch_anchors
from locosoil.systems.soil.soil_kernel import soil_step, soil_update, update_anchors
from locosoil.systems.soil.soil_reference import SoilSolution, feet_mobility
from locosoil.systems.soil.soil_reference_path import ReferencePath
from locosoil.systems.soil.soil_law import SoilLaw

SCHEMES = ("implicit", "explicit")
MOBILITY_REFRESH_STEPS = 10  # the implicit scheme's mobility terms are recomputed every 10 steps


@TemplateSystem.define("SoilContactForce_", T_list=[float, AutoDiffXd])
def SoilContactForce_(T):
    class Impl(ReferencePath, LeafSystem_[T]):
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
            use_kernel: False runs the float system on the reference path too (tests compare).
            legs: the feet of another robot than the paper's: per leg (LEG_NAMES order) the
                floating Body, its three joint names, the foot's Body, the foot point in it (m)
                and the foot's radius (m) (serial_leg.SerialChainArrays); None: the paper's.
                Another robot's soil runs the kernel path only (float, anchors in the state).
            ground: a KernelGround (ground_frames.py): the height map each foot's law follows
                (normal along the surface normal) and the soil patches with their laws; None:
                flat at z = 0, one soil. A ground runs the kernel path only.

        Hot path: one compiled `soil_update` (soil_step on the stored mobility terms) per plant
        step. Scalar types: float and AutoDiffXd; the AutoDiffXd instance runs the reference path
        on an AutoDiffXd copy of the plant (build with mobility_refresh_steps=0 and fixed anchors
        to linearize).
        """

        def _construct(self, plant, law: SoilLaw, time_step: float, scheme: str = "implicit",
                       mobility_refresh_steps: int = MOBILITY_REFRESH_STEPS, fixed_anchors=None,
                       use_kernel: bool = True, legs=None, ground=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._legs = legs
            self._ground_arg = ground
            self._ground = ground if ground is not None else KernelGround()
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
            self._use_kernel = bool(use_kernel)
            # The kernel path: float, anchors in the state (see the module docstring).
            self._kernel = self._float and self._fixed_anchors is None and self._use_kernel
            if (legs is not None or ground is not None) and not self._kernel:
                raise ValueError("another robot's soil (legs) or a ground runs the float kernel path only")
            self._ctx = plant.CreateDefaultContext()
            if self._float:
                self._sin, self._cos = math.sin, math.cos
            else:
                from pydrake.math import cos, sin

                self._sin, self._cos = sin, cos
                self._plant_T = plant.ToAutoDiffXd()
                self._ctx_T = self._plant_T.CreateDefaultContext()
                self._feet_T = [self._plant_T.GetFrameByName(foot_frame_name(leg)) for leg in LEG_NAMES]
            if legs is None:
                frames = [plant.GetFrameByName(foot_frame_name(leg)) for leg in LEG_NAMES]
                self._feet = frames  # the Jacobians' points: the foot frames' origins
                self._chains = [LegChain(plant, leg) for leg in LEG_NAMES]
                self._bodies = [f.body().index() for f in frames]
                self._p_BF = [f.GetFixedPoseInBodyFrame().translation() for f in frames]
            else:
                self._feet = [(leg[2].body_frame(), np.asarray(leg[3], float)) for leg in legs]
                self._chains = None  # the reference path is the paper robot's
                self._bodies = [leg[2].index() for leg in legs]
                self._p_BF = [np.asarray(leg[3], float) for leg in legs]
            self._B = plant.MakeActuationMatrix()
            if self._float:
                self._feet_mobility = FeetMobility(plant, self._feet)
            self._nq, self._nv = plant.num_positions(), plant.num_velocities()
            self._na = plant.num_actuators()
            n = len(self._feet)
            self._zero3 = np.zeros(3) if self._float else np.array([AutoDiffXd(0.0)] * 3, dtype=object)

            self._state_port = self.DeclareVectorInputPort("state", self._nq + self._nv)
            self._actuation_port = self.DeclareVectorInputPort("actuation", self._na)
            if self._fixed_anchors is None:
                self._anchor_index = self.DeclareDiscreteState(3 * n)  # [a_x, a_y, slip] per foot
            # Mobility: [valid, W (3n x 3n), J M^-1 B (3n x na), J M^-1 (tau_g - C v) (3n)], row-major.
            m = 3 * n
            self._mob_slices = (slice(1, 1 + m * m), slice(1 + m * m, 1 + m * m + m * self._na),
                                slice(1 + m * m + m * self._na, 1 + m * m + m * self._na + m))
            if self._stateful_mobility:
                self._mobility_index = self.DeclareDiscreteState(1 + m * m + m * self._na + m + n)
            if self._kernel:
                self._entry_index = self.DeclareDiscreteState(np.full(n, -1.0))  # the soil each foot entered
                self.DeclarePeriodicDiscreteUpdateEvent(self._h, 0.0, self._Update)
                self.DeclareInitializationDiscreteUpdateEvent(self._InitializeKernel)
                self._kernel_args = self._KernelConstants()
                # Scratch (StepValues' and the initialization's) and the explicit scheme's (unused) mobility.
                self._scratch = SoilSolution(n, self._nv, True)
                self._no_mobility = np.zeros(1 + 9 * n * n + 3 * n * self._na + 3 * n)
                if self._stateful_mobility:  # soil_update's fresh terms, and the tree they are computed on
                    self._scratch_mobility = np.zeros(self._feet_mobility.size + n)
                    self._tree_args = self._feet_mobility.arrays
            elif self._fixed_anchors is None:
                self.DeclarePeriodicDiscreteUpdateEvent(self._h, 0.0, self._UpdateAnchors)
                self.DeclareInitializationDiscreteUpdateEvent(self._InitializeAnchors)
            nv = self._nv
            self._solution = self.DeclareCacheEntry(
                description="soil solution",
                value_producer=ValueProducer(
                    allocate=lambda: AbstractValue.Make(SoilSolution(n, nv, self._kernel)),
                    calc=self._CalcKernelSolution if self._kernel else self._CalcSolution,
                ),
                # (time: the kernel path's scheduled mobility refresh)
                prerequisites_of_calc={self.all_input_ports_ticket(), self.all_state_ticket(), self.time_ticket()},
            )
            if self._kernel:
                self.DeclareVectorOutputPort("generalized_forces", nv,
                                             lambda c, o: o.SetFromVector(self._solution.Eval(c).tau),
                                             prerequisites_of_calc={self._solution.ticket()})
            else:
                self.DeclareVectorOutputPort("generalized_forces", nv, self._CalcGeneralizedForces,
                                             prerequisites_of_calc={self._solution.ticket()})
            forces = [ExternallyAppliedSpatialForce_[T]() for _ in range(n)]
            for f, body, p in zip(forces, self._bodies, self._p_BF):
                f.body_index = body
                f.p_BoBq_B = p
            self._forces = forces
            sol_ticket = {self._solution.ticket()}
            self.DeclareAbstractOutputPort("spatial_forces", lambda: AbstractValue.Make(list(forces)),
                                           self._CalcSpatialForces, prerequisites_of_calc=sol_ticket)
            self.DeclareVectorOutputPort("contact_state", FIELDS_PER_FOOT * n, self._CalcContactState,
                                         prerequisites_of_calc=sol_ticket)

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
            return np.array(context.get_discrete_state(self._anchor_index).CopyToVector())

        def CalcMobility(self, x):
            """[1, W, J M^-1 B, J M^-1 (tau_g - C v), the feet below the surface (4: 1/0)] flattened
            at plant state x (what a refresh writes; the kernel reads the terms by offset)."""
            below = self._InSoil(x)
            if self._float:  # compiled (systems/multibody/floating_tree.py), Drake's to 1e-12
                return np.r_[self._feet_mobility(x), below]
            mob = feet_mobility(self._plant_T, self._ctx_T, self._feet_T, self._B.astype(object), x, floating=False)
            return np.concatenate([mob, np.array([AutoDiffXd(b) for b in below], dtype=object)])

        def _KernelConstants(self):
            chain, qi, vi = SerialChainArrays(self._plant, self._legs or RobotLegs(self._plant))
            row = lambda law: [law.K_N, law.damping, law.n, float(law.nonlinear), law.K_H, law.B_H, law.mu]
            return (chain, qi, vi, *self._ground.arrays(self._law, row))

        def _InSoil(self, x) -> list:
            """Per foot 1.0 where it is in the soil at plant state x (along the ground's normal), else 0.0."""
            if not self._ground.mapped and not self._kernel:
                return [1.0 if value_of(p[2]) < 0.0 else 0.0 for p in self._FootPoints(x)]
            chain, qi, vi, _, _, grid, meta = self._kernel_args
            out, depth = np.zeros((4, 9)), np.zeros((4, 2))
            serial_foot_kinematics(np.asarray(x, float), self._nq, chain, qi, vi, out)
            contact_frames(out, chain, grid, meta, np.zeros((4, 12)), depth)
            return [1.0 if d > 0.0 else 0.0 for d in depth[:, 0]]

        def _MobilityVector(self, context, x):
            """The flat mobility terms: the state's when valid, else from x (explicit: unread zeros)."""
            if self._stateful_mobility:
                mob = context.get_discrete_state(self._mobility_index).CopyToVector()
                if (mob[0] if self._float else value_of(mob[0])) == 1.0:
                    return mob
            return self.CalcMobility(x) if self._implicit or not self._kernel else self._no_mobility

        def _SolveKernel(self, context, sol):
            """Solves the step into sol (no mobility state); returns the feet released in the soil."""
            x = self._state_port.Eval(context)
            return soil_step(x, self._nq, self._actuation_port.Eval(context),
                             context.get_discrete_state(self._anchor_index).CopyToVector(),
                             context.get_discrete_state(self._entry_index).CopyToVector(), *self._kernel_args,
                             self._h, self._implicit, self._MobilityVector(context, x),
                             sol.out, sol.slipping, sol.tau, sol.anchors_out, sol.entry_out, sol.depth)

        def _SolveStep(self, context, sol):
            """The step's solve, re-solved on fresh terms when a foot entered or left the soil since
            they were computed, or the solve released a foot in the soil (on lagging terms a
            landing foot may be left sinking unloaded): one compiled call (`soil_update`), into sol.
            Sets and returns sol.fresh: fresh terms to store (also on a scheduled refresh), or None."""
            sol.fresh = None
            if not self._stateful_mobility:
                self._SolveKernel(context, sol)
                return None
            disc, x = context.get_discrete_state(), self._state_port.Eval(context)
            stored = disc.get_vector(self._mobility_index).CopyToVector()
            if stored[0] != 1.0:  # before the initialization: the terms at x
                stored = self.CalcMobility(x)
            now = round(context.get_time() / self._h) % self._refresh == 0
            fresh = self._scratch_mobility
            if soil_update(x, self._nq, self._nv, self._actuation_port.Eval(context),
                           disc.get_vector(self._anchor_index).CopyToVector(),
                           disc.get_vector(self._entry_index).CopyToVector(), stored, now, *self._kernel_args, self._h,
                           self._tree_args, sol.out, sol.slipping, sol.tau, sol.anchors_out, sol.entry_out,
                           sol.depth, fresh):
                sol.fresh = fresh.copy()
            return sol.fresh

        def _CalcKernelSolution(self, context, abstract):
            self._SolveStep(context, abstract.get_mutable_value())

        def StepValues(self, context):
            """What the kernel path's per-step update writes, from `context` (solved again, into a
            scratch solution): (this step's generalized force (nv), the anchors after it (12), the
            refreshed mobility terms or None)."""
            fresh = self._SolveStep(context, self._scratch)
            return self._scratch.tau.copy(), self._scratch.anchors_out.copy(), fresh

        def NextAnchors(self, context) -> np.ndarray:
            """The anchors after the step from `context` (12): an airborne foot's follows it, a
            slipping foot's moves so that the spring alone gives the capped force."""
            if self._kernel:  # what the step writes (on a map, the kernel's own frames)
                return self.StepValues(context)[1]
            sol = self._solution.Eval(context)
            out = np.hstack([np.array(sol.force, float), np.array(sol.p, float), np.array(sol.u, float)])
            new = np.zeros(12)
            update_anchors(out, np.array(sol.slipping, np.bool_), np.array(self.anchors(context), float),
                           np.full(4, self._law.K_H), new)
            return new

        @property
        def mobility_refresh_steps(self) -> int:
            return self._refresh_arg

        def _Update(self, context, ds):
            """The kernel path's per-step update: the anchors, the entries and (refreshed) the
            mobility terms of the step's solution, the cache entry that the plant's step read its
            force from at this state (one solve a step)."""
            sol = self._solution.Eval(context)
            if sol.fresh is not None:
                ds.get_mutable_vector(self._mobility_index).SetFromVector(sol.fresh)
            ds.get_mutable_vector(self._anchor_index).SetFromVector(sol.anchors_out)
            ds.get_mutable_vector(self._entry_index).SetFromVector(sol.entry_out)

        def _FootPoints(self, x):
            """The feet's contact points p_WF (per foot [x, y, z], m) at plant state x."""
            if self._chains is not None:
                return foot_kinematics(self._chains, list(x), self._nq, self._sin, self._cos)[0]
            chain, qi, vi = self._kernel_args[:3]
            out = np.zeros((len(self._feet), 9))
            serial_foot_kinematics(np.asarray(x, float), self._nq, chain, qi, vi, out)
            return out[:, 3:6].tolist()

        def _InitializeKernel(self, context, ds):
            x = self._state_port.Eval(context)
            anchors = np.zeros(12)
            chain, qi, vi, _, _, grid, meta = self._kernel_args
            out = np.zeros((4, 9))
            serial_foot_kinematics(np.asarray(x, float), self._nq, chain, qi, vi, out)
            touch_anchors(out, chain, grid, meta, anchors, 3, 0)  # where each foot meets its tangent plane
            ds.get_mutable_vector(self._anchor_index).SetFromVector(anchors)
            mob = self.CalcMobility(x) if self._implicit else self._no_mobility
            if self._stateful_mobility:
                ds.get_mutable_vector(self._mobility_index).SetFromVector(mob)
            entry = np.full(4, -1.0)  # the put-down's feet enter the soil they stand over
            sol = self._scratch
            soil_step(x, self._nq, self._actuation_port.Eval(context), anchors, entry, *self._kernel_args, self._h,
                      self._implicit, mob, sol.out, sol.slipping, sol.tau, sol.anchors_out, sol.entry_out, sol.depth)
            ds.get_mutable_vector(self._entry_index).SetFromVector(sol.entry_out)

        def _CalcSpatialForces(self, context, output):
            sol = self._solution.Eval(context)
            for i, f in enumerate(self._forces):
                force = sol.force[i] if self._float else np.array(sol.force[i], dtype=object)
                f.F_Bq_W = SpatialForce_[T](self._zero3, force)
            output.set_value(self._forces)

        def _CalcContactState(self, context, output: BasicVector):
            sol = self._solution.Eval(context)
            if self._kernel and self._float:  # per foot [d, d_dot, f, p]: the kernel's depth and out[:, 0:6]
                output.SetFromVector(np.hstack([sol.depth, sol.out[:, 0:6]]).ravel())
                return
            y = []
            for i in range(len(self._feet)):
                p, u = sol.p[i], sol.u[i]
                d = sol.depth[i] if self._kernel else (-p[2], -u[2])  # along the ground's normal
                y += [d[0], d[1], *sol.force[i], *p]
            output.SetFromVector(y if self._float else np.array(y, dtype=object))

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._plant, other._law, other._h, other._scheme, other._refresh_arg,
                            other._fixed_anchors, other._use_kernel, other._legs, other._ground_arg, converter=converter)

    return Impl


SoilContactForce = SoilContactForce_[None]  # the float instantiation
