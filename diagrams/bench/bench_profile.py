"""Where a closed-loop second goes (`locosoil bench --profile`), and what one controller tick
costs against the plant work of its period.

`ProfileClosedLoop` times every Python callback the simulator calls (wall clock, one timer pair
per call, wrapped around the systems' methods while the diagram is built and run: the soil's
per-step update and its output, each MPC's tick and latch, the end-effector output, the
saturation counter); what is left of the wall time is Drake's C++ (the plant's step, the
framework, the C++ systems, the loggers). Unlike cProfile it does not slow the Python it
measures, so the shares are the run's own.
"""

import contextlib
import functools
import time

import numpy as np
from pydrake.systems.analysis import Simulator

from locosoil.diagrams.builders.closed_loop import DEFAULT_TARGET, FixScenarioInputs, MakeClosedLoop
from locosoil.diagrams.scenario.schema import Scenario

def _EntryPoints():
    """(label, class, method) of the Python callbacks the simulator calls in a closed loop."""
    from locosoil.systems.control.arm_motion_mpc import ArmMotionMpc
    from locosoil.systems.scene.end_effector_position import EndEffectorPosition
    from locosoil.systems.control.leg_force_mpc import LegForceMpc
    from locosoil.systems.soil.soil_contact_force import SoilContactForce
    from locosoil.systems.control.whole_body_command import SaturationCounter

    return (("soil: per-step update (kernel, mobility refresh)", SoilContactForce, "_Step"),
            ("soil: contact_state output (loggers)", SoilContactForce, "_CalcKernelSolution"),
            ("leg MPC: tick (OSF, model, QP)", LegForceMpc, "_OnTick"),
            ("arm MPC: tick (OSF, model, QP)", ArmMotionMpc, "_OnTick"),
            ("leg MPC: latch", LegForceMpc, "_OnLatch"),
            ("arm MPC: latch", ArmMotionMpc, "_OnLatch"),
            ("end-effector output (logger)", EndEffectorPosition, "_Calc"),
            ("saturation counter", SaturationCounter, "_Count"))


@contextlib.contextmanager
def _Timed(entries, totals):
    """Wraps each entry's method on its class while the diagram is built and run (the
    simulator holds the bound methods it was given at construction); restores them after."""
    saved = []
    for label, cls, name in entries:
        original = cls.__dict__.get(name)
        f = getattr(cls, name)

        def timed(self, *args, _f=f, _label=label, **kwargs):
            t0 = time.perf_counter()
            try:
                return _f(self, *args, **kwargs)
            finally:
                totals[_label] += time.perf_counter() - t0

        saved.append((cls, name, original))
        setattr(cls, name, functools.wraps(f)(timed))
    try:
        yield
    finally:
        for cls, name, original in saved:
            if original is None:
                delattr(cls, name)
            else:
                setattr(cls, name, original)


def ProfileClosedLoop(terrain: str = "sand", duration: float = 1.0, settle: float = 0.5) -> dict:
    """Per entry: us per plant step and share of the wall time, over `duration` s of a settled
    reach on `terrain`; "Drake C++ (plant step, framework, C++ systems, loggers)" is the rest."""
    s = Scenario(terrain=terrain, duration=settle + duration, target=list(DEFAULT_TARGET))
    entries = _EntryPoints()
    totals = {label: 0.0 for label, _, _ in entries}
    with _Timed(entries, totals):
        diagram, info, _ = MakeClosedLoop(s)
        sim = Simulator(diagram)
        FixScenarioInputs(diagram, sim.get_mutable_context(), s)
        sim.AdvanceTo(settle)
        for k in totals:
            totals[k] = 0.0
        t0 = time.perf_counter()
        sim.AdvanceTo(settle + duration)
        wall = time.perf_counter() - t0
    steps = duration / info.time_step
    python = sum(totals.values())
    rows = [{"entry": k, "us_per_step": v / steps * 1e6, "share": v / wall} for k, v in totals.items()]
    rows.append({"entry": "Drake C++ (plant step, framework, C++ systems, loggers)",
                 "us_per_step": (wall - python) / steps * 1e6, "share": (wall - python) / wall})
    rows.sort(key=lambda r: -r["share"])
    return {"terrain": terrain, "seconds": duration, "wall_s": wall, "us_per_step": wall / steps * 1e6,
            "realtime_factor": duration / wall, "rows": rows}


def FormatProfile(p: dict) -> str:
    lines = [f"profile: {p['seconds']:g} s of a settled reach on {p['terrain']}, {p['us_per_step']:.1f} us per "
             f"plant step (real-time factor {p['realtime_factor']:.2f}); wall time by entry point:"]
    for r in p["rows"]:
        lines.append(f"  {r['share'] * 100:6.1f} %  {r['us_per_step']:7.1f} us/step  {r['entry']}")
    return "\n".join(lines)


def TickMicroseconds(terrain: str = "sand", repeats: int = 200) -> dict:
    """Wall time (us) of one leg-MPC and one arm-MPC tick (OSF evaluation included) at a settled
    reach, the plant's step at that state, and each tick against a tenth of its period's plant
    work (0.1 T / h plant steps): below 1 meets the performance issue's target."""
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder

    from locosoil.models.robots.robot import AddRobot

    s = Scenario(terrain=terrain, duration=2.0, target=list(DEFAULT_TARGET))
    diagram, info, _ = MakeClosedLoop(s)
    sim = Simulator(diagram)
    FixScenarioInputs(diagram, sim.get_mutable_context(), s)
    sim.AdvanceTo(1.0)
    root = sim.get_context()
    out = {}
    for name, key in (("leg_force_mpc", "leg"), ("arm_motion_mpc", "arm")):
        sys = diagram.GetSubsystemByName(name)
        ctx = sys.GetMyContextFromRoot(root)
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            sys._Tick(ctx)
            times.append(time.perf_counter() - t0)
        out[f"{key}_tick_us"] = float(np.percentile(times, 50) * 1e6)
    # The plant's step at this state, alone (its inputs fixed to what the loop applies).
    plant = diagram.GetSubsystemByName("station").GetSubsystemByName("plant")
    pc = plant.GetMyContextFromRoot(root)
    x = plant.GetPositionsAndVelocities(pc).copy()
    builder = DiagramBuilder()
    alone, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=info.time_step, use_sampled_output_ports=False),
                                 builder)
    AddRobot(alone)
    alone.Finalize()
    c = alone.CreateDefaultContext()
    alone.get_actuation_input_port().FixValue(c, plant.get_actuation_input_port().Eval(pc))
    alone.get_applied_generalized_force_input_port().FixValue(c, plant.get_applied_generalized_force_input_port().Eval(pc))
    times = []
    for k in range(repeats * 5):
        x[-1] += 1e-12  # a new state each time: nothing cached
        alone.SetPositionsAndVelocities(c, x)
        t0 = time.perf_counter()
        alone.EvalUniquePeriodicDiscreteUpdate(c)
        times.append(time.perf_counter() - t0)
    plant_us = float(np.percentile(times, 50) * 1e6)
    budget = 0.1 * s.controller.leg.horizon.period / info.time_step * plant_us
    out.update({"plant_step_us": plant_us, "tick_budget_us": budget,
                "leg_over_budget": out["leg_tick_us"] / budget, "arm_over_budget": out["arm_tick_us"] / budget})
    return out
