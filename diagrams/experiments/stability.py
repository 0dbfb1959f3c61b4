"""`TerrainStability`: the station's modes and the MPCs' closed loops on one terrain, plus the
stiffness and controller-period sweeps. It builds and simulates the diagrams; the algebra is in
analysis.dynamics.linearization and analysis.dynamics.stability.

The controllers' models are taken from the closed loop standing still (target = the end
effector's standing position) after 0.1 s: the leg MPC's (A, B, B_w, Psi) and the arm MPC's.
"Ground" models: the leg MPC's model rebuilt with another soil's K_i, B_i in its sinkage rows,
while the gains stay those of the model soil (sand): the paper's one-controller-for-all claim.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from locosoil.analysis.dynamics import stability
from locosoil.diagrams.builders.linearization import LinearizeStation, StandingEquilibrium
from locosoil.diagrams.scenario.schema import Scenario
from locosoil.models.robots.robot import LEG_NAMES, RobotGeometry
from locosoil.models.soils.terrains import SOFT_TERRAINS, terrain
from locosoil.systems.control.leg_model import NX, LegModel
from locosoil.systems.control.linear_mpc import LinearMpc, MpcHorizon
from locosoil.systems.soil.soil_law import SoilLaw, normal_force_derivatives

STIFFNESS_SWEEP = np.logspace(4, np.log10(3.4e9), 24)  # N/m, K_N = K_H of the ground
PERIOD_SWEEP = np.array([0.005, 0.01, 0.015, 0.02, 0.025, 0.03, 0.035, 0.04, 0.045, 0.05])  # s
LEG_STATE_NAMES = ([f"trunk_p_{a}" for a in "xyz"] + [f"trunk_theta_{a}" for a in "xyz"]
                   + [f"trunk_w_{a}" for a in "xyz"] + [f"trunk_v_{a}" for a in "xyz"]
                   + [f"{leg}_sinkage" for leg in LEG_NAMES])
ARM_STATE_NAMES = [f"ee_p_{a}" for a in "xyz"] + [f"ee_v_{a}" for a in "xyz"]


@dataclasses.dataclass
class ControllerModels:
    leg_A: np.ndarray
    leg_B: np.ndarray
    leg_Bw: np.ndarray
    leg_Psi: np.ndarray
    leg_soil_K: list
    leg_soil_B: list
    leg_mpc: LinearMpc
    leg_observer_gain: float
    arm_A: np.ndarray
    arm_B: np.ndarray
    arm_Bw: np.ndarray
    arm_mpc: LinearMpc
    arm_observer_gain: float


def ControllerModelsAt(scenario: Scenario) -> ControllerModels:
    """The two MPCs' models after 0.1 s of standing still on the scenario's terrain."""
    from pydrake.systems.analysis import Simulator

    from locosoil.models.errors import ParameterError

    if scenario.target_rpy is not None:
        raise ParameterError(f"target_rpy = {scenario.target_rpy!r} with stability: the analysis linearizes the "
                             "paper's position task of the arm; allowed none")

    from locosoil.diagrams.builders.closed_loop import FixScenarioInputs, MakeClosedLoop
    from locosoil.diagrams.builders.realistic_robot import MakeControllerPlant
    from locosoil.models.robots.robot import END_EFFECTOR

    plant = MakeControllerPlant()
    ee = plant.GetFrameByName(END_EFFECTOR).CalcPoseInWorld(plant.CreateDefaultContext()).translation()
    s = dataclasses.replace(scenario, duration=0.1, target=ee.tolist())  # stand still
    diagram, _, _ = MakeClosedLoop(s)
    sim = Simulator(diagram)
    FixScenarioInputs(diagram, sim.get_mutable_context(), s)
    sim.AdvanceTo(0.1)
    root = sim.get_context()
    leg = diagram.GetSubsystemByName("leg_force_mpc")
    arm = diagram.GetSubsystemByName("arm_motion_mpc")
    leg_ctx, arm_ctx = leg.GetMyContextFromRoot(root), arm.GetMyContextFromRoot(root)
    A, B, _, _, Bw = leg.linearization(leg_ctx)
    Psi, K, Bs = leg.model_terms(leg_ctx)
    a_A, a_B, _, _, a_Bw = arm.linearization(arm_ctx)
    cfg = s.controller
    return ControllerModels(A, B, Bw, Psi, K, Bs, leg.MpcAt(leg_ctx), cfg.leg.observer_gain, a_A, a_B, a_Bw,
                            arm.MpcAt(arm_ctx), cfg.arm.observer_gain)


def GroundSinkageTerms(soil, load: float) -> tuple:
    """(K_i, B_i) of a soil's normal law linearized at the standing load per foot (N)."""
    law = SoilLaw.FromParameters(soil, soil.static_sinkage(load))
    d = soil.static_sinkage(load)
    k, b = normal_force_derivatives(law, d, 1e-9)  # penetrating side: the damper acts
    return [k] * len(LEG_NAMES), [max(b, 1e-9)] * len(LEG_NAMES)


def LegLoopOnGround(m: ControllerModels, K, Bs, period: float | None = None, mpc: LinearMpc | None = None):
    """The leg MPC's closed-loop matrix when the ground's sinkage terms are (K, Bs)."""
    T = period or m.leg_mpc.horizon.period
    A, B, Bw = LegModel(m.leg_Psi, K, Bs, T)
    gains = stability.MpcFeedback(mpc or m.leg_mpc)
    return stability.LegClosedLoop(gains, A, B, Bw, m.leg_Psi, m.leg_observer_gain)


def LegMpcAtPeriod(m: ControllerModels, T: float) -> LinearMpc:
    """The leg MPC rebuilt at period T (same weights, horizon 10, control horizon 3)."""
    base = m.leg_mpc
    A, B, _ = LegModel(m.leg_Psi, m.leg_soil_K, m.leg_soil_B, T)
    mpc = LinearMpc(NX, base.nu, NX, MpcHorizon(T, base.N, base.Nc), Q=base.Q, R=base.R, Ru=base.Ru,
                    u_min=base.u_min, u_max=base.u_max, y_max=base.y_max)
    mpc.SetModel(A, B, np.eye(NX))
    return mpc


def _least_damped(Acl, T):
    modes = stability.Modes(Acl, [str(i) for i in range(Acl.shape[0])], T)
    finite = [md for md in modes if np.isfinite(md.frequency_hz)]
    return min(finite, key=lambda md: md.damping_ratio) if finite else modes[0]


def TerrainStability(name: str, sweeps: bool = True, simulate: bool = True) -> dict:
    """Everything `locosoil stability` reports for one terrain, as JSON-ready data. `sweeps`:
    the model-based stiffness and period sweeps (fast); `simulate`: the same sweeps on the full
    closed loop in simulation, and the full loop's tick map linearized by finite differences of
    the simulator at each period (~50 s)."""
    scenario = Scenario(terrain=name)
    eq = StandingEquilibrium(scenario)
    lin = LinearizeStation(scenario, eq)
    modes = stability.Modes(lin.A, lin.state_names, lin.time_step,
                            velocity_states=stability.VelocityStates(lin.state_names))
    m = ControllerModelsAt(scenario)
    leg_gains = stability.MpcFeedback(m.leg_mpc)
    arm_gains = stability.MpcFeedback(m.arm_mpc)
    leg_cl = stability.LegClosedLoop(leg_gains, m.leg_A, m.leg_B, m.leg_Bw, m.leg_Psi, m.leg_observer_gain)
    arm_cl = stability.ArmClosedLoop(arm_gains, m.arm_A, m.arm_B, m.arm_Bw, m.arm_observer_gain)
    T = m.leg_mpc.horizon.period
    leg_names = stability.ClosedLoopStateNames(LEG_STATE_NAMES, m.leg_B.shape[1], m.leg_Bw.shape[1])
    arm_names = stability.ClosedLoopStateNames(ARM_STATE_NAMES, m.arm_B.shape[1], m.arm_Bw.shape[1])
    load = RobotGeometry().total_mass * 9.81 / 4
    grounds = {}
    for g in SOFT_TERRAINS + ("concrete",):
        K, Bs = GroundSinkageTerms(terrain(g), load)
        grounds[g] = stability.SpectralRadius(LegLoopOnGround(m, K, Bs))
    out = {
        "terrain": name,
        "time_step": lin.time_step,
        "equilibrium_residual": lin.equilibrium_residual,
        "open_loop_eigenvalues": [[float(z.real), float(z.imag)] for z in np.linalg.eigvals(lin.A)],
        "open_loop_spectral_radius": stability.SpectralRadius(lin.A),
        "modes": [md.to_json() for md in modes],
        "closed_loop_spectral_radius": {"leg": stability.SpectralRadius(leg_cl), "arm": stability.SpectralRadius(arm_cl)},
        # Without the observer's block (1 - L): the MPC's state feedback on its model alone.
        "mpc_loop_spectral_radius": {"leg": stability.SpectralRadius(leg_cl[:-6, :-6]),
                                     "arm": stability.SpectralRadius(arm_cl[:-3, :-3])},
        "observer_eigenvalue": {"leg": 1.0 - m.leg_observer_gain, "arm": 1.0 - m.arm_observer_gain},
        "soil_modes": SoilModes(modes),
        "closed_loop_eigenvalues": {
            "leg": [[float(z.real), float(z.imag)] for z in np.linalg.eigvals(leg_cl)],
            "arm": [[float(z.real), float(z.imag)] for z in np.linalg.eigvals(arm_cl)]},
        "closed_loop_modes": {"leg": [md.to_json() for md in stability.Modes(leg_cl, leg_names, T)[:6]],
                              "arm": [md.to_json() for md in stability.Modes(arm_cl, arm_names, T)[:6]]},
        "controller_period": T,
        "controllable": {"leg": stability.IsControllable(m.leg_A, m.leg_B),
                         "arm": stability.IsControllable(m.arm_A, m.arm_B)},
        "observable": {"leg": stability.IsObservable(m.leg_A, m.leg_mpc.C),
                       "arm": stability.IsObservable(m.arm_A, m.arm_mpc.C)},
        "leg_model_soil": "sand",
        "leg_spectral_radius_on_ground": grounds,
    }
    if sweeps:
        out["stiffness_sweep"] = StiffnessSweep(m)
        out["period_sweep"] = PeriodSweep(m)
    if simulate:
        out["simulated_stiffness_sweep"] = SimulatedSweep("stiffness", SIM_STIFFNESS, name)
        out["simulated_period_sweep"] = SimulatedSweep("period", SIM_PERIODS, name)
        out["full_loop"] = FullLoopFigures(name)
    return out


def SoilModes(modes, count: int = 4) -> list:
    """The station's fastest modes (largest |s|): the feet bouncing on the soil spring through the
    knees and hips. With the backward-Euler soil they are real (overdamped) at h = 0.5 ms."""
    finite = [md for md in modes if np.isfinite(md.frequency_hz)]
    return [md.to_json() for md in sorted(finite, key=lambda md: -abs(md.s))[:count]]


SIM_STIFFNESS = np.logspace(4, np.log10(3.4e9), 10)  # N/m
SIM_PERIODS = np.array([0.005, 0.01, 0.02, 0.025, 0.03, 0.035, 0.04, 0.05])  # s


def _decay_per_tick(times, ee, target, t0: float, T: float):
    """Per-tick factor of the end-effector error's decay after t0 (a log-linear fit), or None."""
    err = np.linalg.norm(ee - np.asarray(target)[:, None], axis=0)
    mask = (times >= t0) & (err > 0)
    if mask.sum() < 10:
        return None
    slope = np.polyfit(times[mask], np.log(err[mask]), 1)[0]
    return float(np.exp(slope * T))


def SimulatedSweep(kind: str, values, terrain_name: str = "sand", duration: float = 3.0) -> dict:
    """The full closed loop (Drake simulation, not a model) reaching the terrain's case-1 target
    for `duration` s, with the ground's K_N = K_H = value (kind "stiffness", sand's damping) or
    both MPCs at period = value (kind "period"). Per value: held (error < 5 mm, no fall), the
    final error, and the error's decay per 20 ms after 2 s (a log-linear fit): above 1 the loop
    is unstable even where the error is still small at the end."""
    from locosoil.diagrams.builders.closed_loop import RunReach
    from locosoil.diagrams.scenario.schema import SoilOverrides
    from locosoil.diagrams.experiments.table_iii import CaseOneTarget

    target = CaseOneTarget(terrain_name)
    rows = []
    for v in values:
        s = Scenario(terrain=terrain_name, duration=duration, target=target)
        if kind == "stiffness":
            s.soil = SoilOverrides(K_N=float(v), K_H=float(v))
        else:
            s.controller = WithPeriod(s.controller, float(v))
        r, logs = RunReach(s)
        held = r.failure is None and max(r.error_abs) <= 5e-3
        rows.append({"value": float(v), "held": bool(held), "error_max": float(max(r.error_abs)),
                     "failure": r.failure, "tilt_max_deg": r.trunk_tilt_max_deg,
                     "decay_per_tick": _decay_per_tick(logs.times, logs.ee, target, 2.0, 0.02) if held else None})
    for r in rows:
        r["stable"] = bool(r["held"] and r["decay_per_tick"] is not None and r["decay_per_tick"] < 1.0)
    stable = [r["value"] for r in rows if r["stable"]]
    unstable = [r["value"] for r in rows if not r["stable"]]
    return {"kind": kind, "rows": rows, "stable_range": [min(stable), max(stable)] if stable else None,
            "unstable_values": unstable}


def StiffnessSweep(m: ControllerModels, stiffness=STIFFNESS_SWEEP) -> dict:
    """Leg closed loop (gains of the sand model) on grounds of K_N = K_H = K with sand's damping."""
    sand = terrain("sand")
    rows = []
    for K in stiffness:
        ground = dataclasses.replace(sand, K_N=float(K), K_H=float(K))
        Kd, Bd = GroundSinkageTerms(ground, RobotGeometry().total_mass * 9.81 / 4)
        Acl = LegLoopOnGround(m, Kd, Bd)
        md = _least_damped(Acl, m.leg_mpc.horizon.period)
        rows.append({"K": float(K), "spectral_radius": stability.SpectralRadius(Acl),
                     "least_damped": {"frequency_hz": md.frequency_hz, "damping_ratio": md.damping_ratio}})
    unstable = [r["K"] for r in rows if r["spectral_radius"] >= 1.0]
    return {"rows": rows, "unstable_below_K": max(unstable) if unstable else None}


def PeriodSweep(m: ControllerModels, periods=PERIOD_SWEEP) -> dict:
    """Leg and arm closed loops with the MPCs rebuilt at each period (their own models)."""
    from locosoil.systems.control.arm_motion_mpc import ArmModel

    rows = []
    for T in periods:
        leg_mpc = LegMpcAtPeriod(m, float(T))
        Acl = LegLoopOnGround(m, m.leg_soil_K, m.leg_soil_B, float(T), leg_mpc)
        arm_mpc, aA, aB, aBw = ArmModel(m.arm_mpc, m.arm_A, m.arm_B, float(T), m.arm_mpc.horizon.period)
        Aarm = stability.ArmClosedLoop(stability.MpcFeedback(arm_mpc), aA, aB, aBw, m.arm_observer_gain)
        md = _least_damped(Acl, float(T))
        rows.append({"period": float(T), "leg_spectral_radius": stability.SpectralRadius(Acl),
                     "arm_spectral_radius": stability.SpectralRadius(Aarm),
                     "leg_decay_rate": float(-np.log(stability.SpectralRadius(Acl)) / T),
                     "leg_least_damped": {"frequency_hz": md.frequency_hz, "damping_ratio": md.damping_ratio}})
    unstable = [r["period"] for r in rows if max(r["leg_spectral_radius"], r["arm_spectral_radius"]) >= 1.0]
    return {"rows": rows, "unstable_from_period": min(unstable) if unstable else None}


def WithPeriod(config, period: float):
    """The controller configuration with both MPCs at `period` (s), horizons 10 and 3."""
    h = MpcHorizon(float(period), 10, 3)
    return dataclasses.replace(config, leg=dataclasses.replace(config.leg, horizon=h),
                               arm=dataclasses.replace(config.arm, horizon=MpcHorizon(float(period), 10, 3)),
                               command=dataclasses.replace(config.command, period=float(period)))


# ---- the full closed loop, linearized by finite differences of the simulator over one tick ----
LEG_KEYS = ("tau", "f", "d_hat", "x_prev", "a0")  # the leg MPC's states that carry over a tick
ARM_KEYS = ("tau", "F", "a_hat", "x_prev")


def _log_quaternion(q):
    """Rotation vector of a unit quaternion (w, x, y, z)."""
    w, v = q[0], np.asarray(q[1:4])
    n = np.linalg.norm(v)
    return np.zeros(3) if n < 1e-15 else 2.0 * np.arctan2(n, w) * v / n


class FullLoopMap:
    """The closed loop's map over one controller tick, x_k -> x_k+1, at a settled reach, in the
    coordinates z = [trunk rotation vector (3, about the settled orientation), the rest of q (21),
    v (24), the soil's anchors (12), the leg MPC's held torques, forces, disturbance estimate,
    last measurement and drift (52), the arm MPC's (18)]. The soil's mobility terms are recomputed
    from the perturbed plant state (as a refresh would); the MPCs' other Context state (their
    models, references, warm starts: the abstract state and the reference slices) is that of the
    settled Context in every step, as small perturbations do not change it."""

    def __init__(self, scenario, settle: float = 3.0):
        from pydrake.systems.analysis import Simulator

        from locosoil.diagrams.builders.closed_loop import FixScenarioInputs, MakeClosedLoop

        self.config = scenario.controller
        self.T = self.config.leg.horizon.period
        self.diagram, _, _ = MakeClosedLoop(dataclasses.replace(scenario, duration=settle + 1.0))
        sim = Simulator(self.diagram)
        FixScenarioInputs(self.diagram, sim.get_mutable_context(), scenario)
        settle = round(settle / self.T) * self.T  # on a tick: the map starts right at an update
        sim.AdvanceTo(settle)
        self.context = sim.get_context().Clone()
        d = self.diagram
        self.station = d.GetSubsystemByName("station")
        self.plant = self.station.GetSubsystemByName("plant")
        self.soil = self.station.GetSubsystemByName("soil")
        self.leg = d.GetSubsystemByName("leg_force_mpc")
        self.arm = d.GetSubsystemByName("arm_motion_mpc")
        self.q0 = self.plant.GetPositions(self.plant.GetMyContextFromRoot(self.context))[0:4].copy()
        self.z0 = self.Extract(self.context)

    def Extract(self, context) -> np.ndarray:
        pc = self.plant.GetMyContextFromRoot(context)
        x = self.plant.GetPositionsAndVelocities(pc)
        from locosoil.systems.sensing.state_noise import quaternion_multiply

        # The rotation of q relative to q0, in world: q = exp(theta) q0, so exp(theta) = q q0^-1.
        q0_inv = np.array([self.q0[0], -self.q0[1], -self.q0[2], -self.q0[3]])
        parts = [_log_quaternion(quaternion_multiply(x[0:4], q0_inv)), x[4:]]
        sc = self.soil.GetMyContextFromRoot(context)
        parts.append(self.soil.anchors(sc))
        for sys, keys in ((self.leg, LEG_KEYS), (self.arm, ARM_KEYS)):
            st = sys.packed_state(sys.GetMyContextFromRoot(context))
            parts += [st[k] for k in keys]
        return np.concatenate(parts)

    def _Set(self, context, z):
        from locosoil.systems.sensing.state_noise import rotate_quaternion

        pc = self.plant.GetMyMutableContextFromRoot(context)
        nq = self.plant.num_positions()
        q = np.concatenate([rotate_quaternion(self.q0, z[0:3]), z[3:nq - 1]])
        v = z[nq - 1:nq - 1 + self.plant.num_velocities()]
        self.plant.SetPositionsAndVelocities(pc, np.concatenate([q, v]))
        o = nq - 1 + self.plant.num_velocities()
        sc = self.soil.GetMyMutableContextFromRoot(context)
        sc.SetDiscreteState(0, z[o:o + 12])
        sc.SetDiscreteState(1, self.soil.CalcMobility(np.concatenate([q, v])))
        o += 12
        for sys, keys in ((self.leg, LEG_KEYS), (self.arm, ARM_KEYS)):
            slices, values = sys.state_slices, {}
            for k in keys:
                n = slices[k].stop - slices[k].start
                values[k] = z[o:o + n]
                o += n
            sys.SetPackedState(sys.GetMyMutableContextFromRoot(context), values)

    def Step(self, z) -> np.ndarray:
        """z_k+1 from z_k: one tick of the full simulation."""
        from pydrake.systems.analysis import InitializeParams, Simulator

        ctx = self.context.Clone()
        self._Set(ctx, z)
        sim = Simulator(self.diagram, ctx)
        sim.Initialize(InitializeParams(suppress_initialization_events=True))
        sim.AdvanceTo(self.context.get_time() + self.T)
        return self.Extract(sim.get_context())

    def Jacobian(self, eps: float = 1e-7) -> np.ndarray:
        """d z_k+1 / d z_k by central differences (eps in each coordinate's unit)."""
        n = len(self.z0)
        J = np.zeros((n, n))
        for i in range(n):
            dz = np.zeros(n)
            dz[i] = eps
            J[:, i] = (self.Step(self.z0 + dz) - self.Step(self.z0 - dz)) / (2 * eps)
        return J


FULL_LOOP_PERIODS = np.array([0.02, 0.025, 0.03, 0.035, 0.04])  # s


def FullLoopFigures(terrain_name: str, periods=FULL_LOOP_PERIODS, settle: float = 2.0) -> dict:
    """The full closed loop's tick map linearized (FullLoopMap) at the case-1 reach, settled, for
    each controller period: spectral radius over the live modes (the 12 anchor coordinates are
    neutral, eigenvalue 1: the stance may sit anywhere), its most negative real eigenvalue (the
    flip mode that a long zero-order hold drives through -1), and per 20 ms for comparison."""
    from locosoil.diagrams.experiments.table_iii import CaseOneTarget

    rows = []
    for T in periods:
        s = Scenario(terrain=terrain_name, target=CaseOneTarget(terrain_name))
        s.controller = WithPeriod(s.controller, float(T))
        m = FullLoopMap(s, settle)
        ev = np.linalg.eigvals(m.Jacobian())
        neutral = np.abs(ev - 1.0) < 1e-6
        live = ev[~neutral]
        neg = live[live.real < 0]
        flip = neg[np.argmax(np.abs(neg))] if len(neg) else None
        rho = float(np.abs(live).max())
        rows.append({"period": float(T), "spectral_radius": rho, "per_20ms": rho ** (0.02 / float(T)),
                     "neutral_modes": int(neutral.sum()), "states": len(m.z0),
                     "flip_eigenvalue": None if flip is None else [float(flip.real), float(flip.imag)],
                     "fixed_point_residual": float(np.abs(m.Step(m.z0) - m.z0).max())})
    unstable = [r["period"] for r in rows if r["spectral_radius"] >= 1.0]
    return {"rows": rows, "unstable_from_period": min(unstable) if unstable else None}
