"""BekkerSoilForce: the terramechanics foot-soil reaction (Bekker-Wong pressure-sinkage with plastic
footprints, Janosi-Hanamoto shear; `systems.soil.bekker_law`) as a LeafSystem with the same ports as
SoilContactForce, so the station swaps one for the other.

Time stepping is SoilContactForce's: the step's solution (the compiled `bekker_step` at the step's
start state) is a cache entry that the plant's step reads the generalized force J^T f from
(`generalized_forces`, the plant's `applied_generalized_force`) and that the soil's periodic
discrete update at the same instant writes the feet's memory and the footprints from; the
"implicit" scheme solves the backward-Euler step through the feet's mobility W = J M^-1 J^T
(discrete state, refreshed every `MOBILITY_REFRESH_STEPS` steps, and whenever a pad has touched
down or lifted off since, or a solve releases a pad in the soil: that step is re-solved on the
fresh terms), linearized on the branch the
pad is on (virgin curve or elastic K_e line). "explicit" takes the law at the step's start; it
is stable below `bekker_law.explicit_step_bound` (the stiff elastic branch, A K_e), which the
station enforces.

Ports:
- input `state` ([q; v]) and `actuation` (N m);
- output `generalized_forces` (nv), `spatial_forces` (one per foot, world, at the foot point),
  `contact_state` (SoilContactForce's layout, 8 per foot: d = z, d_dot, f, p_WF);
- output `footprints`: the ring of footprints, [created, then x, y (m), z_p (m, plastic depth),
  sigma_peak (Pa), t_made (s) per footprint] (1 + 5 capacity); `Footprints(context)` returns
  them as rows.
State: the feet's memory (footprint, touching, shear origin, slip; bekker_kernel's layout), the
footprints, the mobility terms and the soil each pad entered (a pad
keeps it while in the soil, across a patch's edge: `ground_frames.keep_entry_soil`).

Initialization: a foot that starts below the surface (the robot put down at its static
sinkage) is taken as pressed there quasi-statically: its footprint's plastic depth is where the
elastic line from the virgin curve at that sinkage meets zero, z_p = z - k z^n / K_e.
Float only: the plastic memory is a hysteresis with no linearization about a footprint.
"""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import BasicVector, LeafSystem

from locosoil.models.robots.robot import LEG_NAMES, foot_frame_name
from locosoil.models.errors import ParameterError
from locosoil.systems.soil.bekker_kernel import FOOT_FIELDS, PRINT_FIELDS, bekker_step
from locosoil.systems.soil.bekker_law import BekkerLaw
from locosoil.systems.soil.contact_state import FIELDS_PER_FOOT
from locosoil.systems.soil.ground_frames import FRAME_FIELDS, KernelGround, contact_frames, soil_index, touch_anchors
from locosoil.systems.multibody.serial_leg import RobotLegs, SerialChainArrays, serial_foot_kinematics
from locosoil.systems.multibody.tree_model import FeetMobility
from locosoil.systems.soil.soil_reference import SoilSolution

MOBILITY_REFRESH_STEPS = 10
FOOTPRINT_CAPACITY = 512  # the ring's size: 64 trot cycles of 4 feet, twice over


class BekkerSoilForce(LeafSystem):
    """See the module docstring.

    Args:
        plant: the finalized plant with the locosoil robot.
        law: the resolved BekkerLaw.
        time_step: the plant's step h (s).
        scheme: "implicit" or "explicit".
        capacity: footprints kept (the oldest are overwritten).
        legs: another robot's feet (SoilContactForce's `legs`); None: the paper robot's. The pad
            under each foot is the soil's (BekkerParameters.foot_radius), whatever the foot.
        ground: SoilContactForce's (a KernelGround of BekkerLaw patches), or None: flat, one soil.
    """

    def __init__(self, plant, law: BekkerLaw, time_step: float, scheme: str = "implicit",
                 capacity: int = FOOTPRINT_CAPACITY, legs=None, ground=None):
        super().__init__()
        if scheme not in ("implicit", "explicit"):
            raise ParameterError(f"soil_scheme = {scheme!r} is unknown: allowed implicit, explicit")
        if not (time_step > 0.0 and math.isfinite(time_step)):
            raise ParameterError(f"time_step = {time_step!r} is out of range: allowed a finite value > 0 (s)")
        self._plant, self._law, self._h = plant, law, float(time_step)
        self._implicit = scheme == "implicit"
        if legs is None:  # the paper robot's foot frames (their origins)
            frames = [plant.GetFrameByName(foot_frame_name(leg)) for leg in LEG_NAMES]
            self._feet = [(f.body().body_frame(), f.GetFixedPoseInBodyFrame().translation()) for f in frames]
        else:  # another robot's (SoilContactForce's `legs`)
            self._feet = [(leg[2].body_frame(), np.asarray(leg[3], float)) for leg in legs]
        self._chain, self._qi, self._vi = SerialChainArrays(plant, legs or RobotLegs(plant))
        self._ground = ground if ground is not None else KernelGround()
        self._laws = [law, *self._ground.patch_laws]
        self._ground_args = self._ground.arrays(law, BekkerLaw.as_vector)  # laws, rects, grid, meta
        self._feet_mobility = FeetMobility(plant, self._feet)  # compiled, Drake's feet_mobility to 1e-12
        self._nq, self._nv, na = plant.num_positions(), plant.num_velocities(), plant.num_actuators()
        n = len(self._feet)
        self._state_port = self.DeclareVectorInputPort("state", self._nq + self._nv)
        self._actuation_port = self.DeclareVectorInputPort("actuation", na)
        self._n_prints = 1 + PRINT_FIELDS * int(capacity)
        free = np.zeros(FOOT_FIELDS * n)
        free[0::FOOT_FIELDS] = -1.0  # no footprint until the initialization (or a touchdown) binds one
        self._feet_index = self.DeclareDiscreteState(free)
        self._prints_index = self.DeclareDiscreteState(self._n_prints)
        self._mobility_index = self.DeclareDiscreteState(1 + 9 * n * n + 3 * n * na + 3 * n + n)  # + loaded pads
        self._entry_index = self.DeclareDiscreteState(np.full(n, -1.0))  # the soil each pad entered
        self.DeclarePeriodicDiscreteUpdateEvent(self._h, 0.0, self._Update)
        self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
        self._scratch = BekkerSolution(n, self._nv, FOOT_FIELDS * n, self._n_prints)  # StepValues', the initialization's
        self._solution = self.DeclareCacheEntry(  # (time: the scheduled mobility refresh)
            description="bekker soil solution",
            value_producer=self._Producer(n),
            prerequisites_of_calc={self.all_input_ports_ticket(), self.all_state_ticket(), self.time_ticket()})
        self.DeclareVectorOutputPort("generalized_forces", self._nv,
                                     lambda c, o: o.SetFromVector(self._solution.Eval(c).tau),
                                     prerequisites_of_calc={self._solution.ticket()})
        forces = [ExternallyAppliedSpatialForce() for _ in range(n)]
        for f, (frame, p) in zip(forces, self._feet):
            f.body_index = frame.body().index()
            f.p_BoBq_B = p
        self._forces = forces
        self.DeclareAbstractOutputPort("spatial_forces", lambda: AbstractValue.Make(list(forces)),
                                       self._CalcSpatialForces, prerequisites_of_calc={self._solution.ticket()})
        self.DeclareVectorOutputPort("contact_state", FIELDS_PER_FOOT * n, self._CalcContactState,
                                     prerequisites_of_calc={self._solution.ticket()})
        self.DeclareStateOutputPort("footprints", self._prints_index)

    def _Producer(self, n):
        from pydrake.systems.framework import ValueProducer

        return ValueProducer(allocate=lambda: AbstractValue.Make(BekkerSolution(n, self._nv, FOOT_FIELDS * n,
                                                                                self._n_prints)),
                             calc=self._CalcSolution)

    @property
    def law(self) -> BekkerLaw:
        return self._law

    @property
    def time_step(self) -> float:
        return self._h

    def Footprints(self, context) -> np.ndarray:
        """The footprints made so far (k x 5: x, y (m), z_p (m, plastic depth), sigma_peak (Pa),
        t_made (s)), oldest first."""
        v = context.get_discrete_state(self._prints_index).CopyToVector()
        return footprint_rows(v)

    def FeetMemory(self, context) -> np.ndarray:
        """Per foot [footprint, touching, a_x, a_y, slip] (4 x 5)."""
        return context.get_discrete_state(self._feet_index).CopyToVector().reshape(-1, FOOT_FIELDS)

    @property
    def mobility_refresh_steps(self) -> int:
        return MOBILITY_REFRESH_STEPS

    def StepValues(self, context):
        """What the per-step update writes, from `context`: (the generalized force (nv), the feet's
        memory (20), the footprints) - the update's work without committing it. The arrays are
        scratch, overwritten by the next call: copy them to keep them."""
        self._Solve(context, self._scratch, fresh=[])
        return self._scratch.tau, self._scratch.feet_out, self._scratch.prints_out

    def CalcMobility(self, x, loaded=(0.0, 0.0, 0.0, 0.0)):
        """[1, W, J M^-1 B, J M^-1 (tau_g - C v), the pads loaded when computed (4)] at state x."""
        return np.r_[self._feet_mobility(x), loaded]

    # ---- the step -------------------------------------------------------------------------------
    def _Solve(self, context, sol, feet=None, prints=None, mob=None, fresh=None, entry=None):
        """Solves the step into sol (and the memory scratch); with a list `fresh`, a step whose pads
        loaded differ from those when the mobility terms were computed, or that releases a pad in
        the soil, is re-solved on fresh terms, appended to it."""
        x = self._state_port.Eval(context)
        feet = context.get_discrete_state(self._feet_index).CopyToVector() if feet is None else feet
        prints = context.get_discrete_state(self._prints_index).CopyToVector() if prints is None else prints
        if mob is None:
            mob = context.get_discrete_state(self._mobility_index).CopyToVector()
            if mob[0] != 1.0:  # a Context that was never initialized
                mob = self.CalcMobility(x)
        entry = context.get_discrete_state(self._entry_index).CopyToVector() if entry is None else entry
        args = (x, self._nq, self._actuation_port.Eval(context), feet, prints, entry, self._chain, self._qi,
                self._vi, *self._ground_args, self._h, self._implicit)
        outs = (sol.out, sol.slipping, sol.tau, sol.feet_out, sol.prints_out, sol.entry_out, context.get_time(),
                sol.depth)
        released = bekker_step(*args, mob, *outs)
        if fresh is not None and self._implicit and (released or np.any((sol.out[:, 2] > 0.0) != (mob[-4:] > 0.5))):
            # Lagging terms across a touchdown or lift-off may leave a pad sinking unloaded: re-solve.
            fresh.append(self.CalcMobility(x))
            bekker_step(*args, fresh[0], *outs)
            fresh[0][-4:] = sol.out[:, 2] > 0.0

    def _CalcSolution(self, context, abstract):
        """The step's solution, and the mobility terms the step stores (re-solved on, or scheduled),
        or None."""
        sol, fresh = abstract.get_mutable_value(), []
        self._Solve(context, sol, fresh=fresh)
        if not fresh and round(context.get_time() / self._h) % MOBILITY_REFRESH_STEPS == 0:
            fresh.append(self.CalcMobility(self._state_port.Eval(context), sol.out[:, 2] > 0.0))
        sol.fresh = fresh[0] if fresh else None

    def _Update(self, context, ds):
        """The per-step update: the feet's memory, the footprints, the entries and (fresh) the
        mobility terms of the step's solution, the cache entry the plant's step read its force from."""
        sol = self._solution.Eval(context)
        ds.get_mutable_vector(self._feet_index).SetFromVector(sol.feet_out)
        ds.get_mutable_vector(self._prints_index).SetFromVector(sol.prints_out)
        ds.get_mutable_vector(self._entry_index).SetFromVector(sol.entry_out)
        if sol.fresh is not None:
            ds.get_mutable_vector(self._mobility_index).SetFromVector(sol.fresh)

    def _Initialize(self, context, ds):
        x = self._state_port.Eval(context)
        out = np.zeros((len(self._feet), 9))
        serial_foot_kinematics(x, self._nq, self._chain, self._qi, self._vi, out)
        _, rects, grid, meta = self._ground_args
        depth, anchors = np.zeros((4, 2)), np.zeros(8)
        contact_frames(out, self._chain, grid, meta, np.zeros((4, FRAME_FIELDS)), depth)
        touch_anchors(out, self._chain, grid, meta, anchors, 2, 0)  # where each pad meets its tangent plane
        laws = [self._laws[soil_index(rects, px, py)] for px, py in out[:, 3:5]]
        feet, prints = initial_memory(laws, out[:, 3:5], depth[:, 0], anchors.reshape(4, 2), self._n_prints)
        mob = self.CalcMobility(x)
        ds.get_mutable_vector(self._feet_index).SetFromVector(feet)
        ds.get_mutable_vector(self._prints_index).SetFromVector(prints)
        self._Solve(context, self._scratch, feet, prints, mob, entry=np.full(4, -1.0))
        ds.get_mutable_vector(self._entry_index).SetFromVector(self._scratch.entry_out)
        mob[-4:] = self._scratch.out[:, 2] > 0.0  # the pads the terms were computed with
        ds.get_mutable_vector(self._mobility_index).SetFromVector(mob)

    # ---- outputs --------------------------------------------------------------------------------
    def _CalcSpatialForces(self, context, output):
        sol = self._solution.Eval(context)
        for i, f in enumerate(self._forces):
            f.F_Bq_W = SpatialForce(np.zeros(3), sol.force[i])
        output.set_value(self._forces)

    def _CalcContactState(self, context, output: BasicVector):
        sol = self._solution.Eval(context)
        y = np.hstack([[*sol.depth[i], *sol.force[i], *sol.p[i]] for i in range(len(self._feet))])
        output.SetFromVector(y)


class BekkerSolution(SoilSolution):
    """SoilSolution's kernel layout plus the step's feet memory and footprints after it."""

    def __init__(self, n_feet: int, nv: int, n_memory: int, n_prints: int):
        super().__init__(n_feet, nv, True)
        self.feet_out, self.prints_out = np.zeros(n_memory), np.zeros(n_prints)

    def __deepcopy__(self, memo):
        c = BekkerSolution(len(self.slipping), len(self.tau), len(self.feet_out), len(self.prints_out))
        for name in ("out", "slipping", "tau", "depth", "anchors_out", "entry_out", "feet_out", "prints_out"):
            getattr(c, name)[:] = getattr(self, name)
        c.fresh = None if self.fresh is None else self.fresh.copy()
        return c


def initial_memory(laws, p_xy: np.ndarray, z: np.ndarray, anchors: np.ndarray, n_prints: int):
    """(feet, prints) for pads at world p_xy (4 x 2) with sinkage z (4, m, along the normal) and
    shear origins `anchors` (4 x 2, world x, y) on soils `laws` (a BekkerLaw per pad): a pad below
    the surface has pressed its footprint there quasi-statically (see the module docstring)."""
    feet = np.zeros(FOOT_FIELDS * len(p_xy))
    prints = np.zeros(n_prints)
    for i, ((px, py), zi, (ax, ay), law) in enumerate(zip(p_xy, z, anchors, laws)):
        o = FOOT_FIELDS * i
        feet[o:o + 4] = [-1.0, 0.0, ax, ay]
        if zi > 0.0 and law is not None:  # (None: a pad on the other soil family's region)
            j = int(prints[0])
            q = 1 + PRINT_FIELDS * j
            sigma = law.k * zi**law.n
            prints[q:q + PRINT_FIELDS] = [px, py, max(zi - sigma / law.K_e, 0.0), sigma, 0.0]
            prints[0] += 1.0
            feet[o:o + 4] = [float(j), 1.0, ax, ay]
    return feet, prints


def footprint_rows(v: np.ndarray) -> np.ndarray:
    """The footprint ring vector (BekkerSoilForce's `footprints` port) as rows (k x 5)."""
    made = int(v[0])
    cap = (len(v) - 1) // PRINT_FIELDS
    rows = v[1:].reshape(cap, PRINT_FIELDS)
    if made <= cap:
        return rows[:made].copy()
    start = made % cap
    return np.vstack([rows[start:], rows[:start]])
