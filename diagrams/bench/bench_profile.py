"""Where a loop's second goes (`locosoil bench --profile`: the reach and the walking trot), and what
one controller tick costs against the plant work of its period.

`ProfileLoop` times every Python method of every locosoil system in the diagram (wall clock, one
timer pair per call, wrapped on the systems' classes while the diagram is built and run: the
simulator holds the bound methods it was given at construction), each method's time exclusive of
the wrapped methods it calls (a tick that Evals an input port is not charged for the upstream
output it computes); what is left of the wall time is Drake's C++ (the plant's step, the framework,
the C++ systems, the loggers). The timers add about 0.5 us a call; unlike cProfile they do not
slow the Python they measure, so the shares are the run's own.
"""

import contextlib
import functools
import inspect
import time

import numpy as np
from pydrake.systems.analysis import Simulator

from locosoil.diagrams.builders.blas_threads import OneBlasThread
from locosoil.diagrams.builders.closed_loop import DEFAULT_TARGET, FixScenarioInputs, MakeClosedLoop
from locosoil.diagrams.scenario.schema import Scenario

CPP_ENTRY = "Drake C++ (plant step, framework, C++ systems, loggers)"


def _LocosoilClasses(diagram) -> list:
    """The classes (and their locosoil base classes) of the diagram's Python systems, recursively."""
    found = []

    def visit(system):
        for sub in system.GetSystems():
            for cls in type(sub).__mro__:
                if cls.__module__.startswith("locosoil.") and cls not in found:
                    found.append(cls)
            if hasattr(sub, "GetSystems"):
                visit(sub)

    visit(diagram)
    return found


def _ClassName(cls) -> str:
    """The class's name, a template instantiation's without its parameters
    (SoilContactForce_[float]'s is SoilContactForce)."""
    return cls.__name__.split("_\U0001d4e3")[0]


@contextlib.contextmanager
def _Timed(classes, totals):
    """Wraps every function defined on each class (dunder methods aside) while open, charging each
    call's time, less that of the wrapped calls inside it, to "Class.method"; restores them after."""
    saved, stack = [], []
    for cls in classes:
        for name, f in list(vars(cls).items()):
            if not inspect.isfunction(f) or name.startswith("__"):
                continue
            label = f"{_ClassName(cls)}.{name}"
            totals.setdefault(label, 0.0)

            def timed(*args, _f=f, _label=label, **kwargs):
                t0 = time.perf_counter()
                stack.append(0.0)
                try:
                    return _f(*args, **kwargs)
                finally:
                    dt = time.perf_counter() - t0
                    totals[_label] += dt - stack.pop()
                    if stack:
                        stack[-1] += dt

            saved.append((cls, name, f))
            setattr(cls, name, functools.wraps(f)(timed))
    try:
        yield
    finally:
        for cls, name, f in saved:
            setattr(cls, name, f)


def _ReachLoop(terrain, duration):
    s = Scenario(terrain=terrain, duration=duration, target=list(DEFAULT_TARGET))
    diagram, info, _ = MakeClosedLoop(s)
    return diagram, info, lambda sim: FixScenarioInputs(diagram, sim.get_mutable_context(), s)


def _WalkingLoop(terrain, duration, gait="trot", speed=0.5):
    from locosoil.diagrams.builders.walking import MakeWalkingLoop, WalkPlan

    walk, _ = WalkPlan(gait, speed, duration=duration)
    diagram, info, _, _ = MakeWalkingLoop(Scenario(terrain=terrain, duration=duration), walk)
    return diagram, info, lambda sim: None


LOOPS = {"reach": _ReachLoop, "walking trot 0.5 m/s": _WalkingLoop}


def ProfileLoop(loop: str = "reach", terrain: str = "sand", duration: float = 1.0, settle: float = 0.5) -> dict:
    """Per method: us per plant step and share of the wall time, over `duration` s of `loop`
    (LOOPS) on `terrain` after `settle` s; CPP_ENTRY is the rest."""
    make = LOOPS[loop]
    classes = _LocosoilClasses(make(terrain, settle + duration)[0])
    totals = {}
    with _Timed(classes, totals):
        diagram, info, fix = make(terrain, settle + duration)
        sim = Simulator(diagram)
        fix(sim)
        with OneBlasThread():
            sim.AdvanceTo(settle)
            for k in totals:
                totals[k] = 0.0
            t0 = time.perf_counter()
            sim.AdvanceTo(settle + duration)
            wall = time.perf_counter() - t0
    steps = duration / info.time_step
    python = sum(totals.values())
    rows = [{"entry": k, "us_per_step": v / steps * 1e6, "share": v / wall} for k, v in totals.items() if v > 0]
    rows.append({"entry": CPP_ENTRY, "us_per_step": (wall - python) / steps * 1e6, "share": (wall - python) / wall})
    rows.sort(key=lambda r: -r["share"])
    return {"loop": loop, "terrain": terrain, "seconds": duration, "wall_s": wall, "us_per_step": wall / steps * 1e6,
            "realtime_factor": duration / wall, "rows": rows}


def FormatProfile(p: dict, top: int = 12) -> str:
    lines = [f"profile: {p['seconds']:g} s of a settled {p['loop']} on {p['terrain']}, {p['us_per_step']:.1f} us per "
             f"plant step (real-time factor {p['realtime_factor']:.2f}, profiled); wall time by method (exclusive):"]
    for r in p["rows"][:top]:
        lines.append(f"  {r['share'] * 100:6.1f} %  {r['us_per_step']:7.1f} us/step  {r['entry']}")
    rest = p["rows"][top:]
    if rest:
        lines.append(f"  {sum(r['share'] for r in rest) * 100:6.1f} %  {sum(r['us_per_step'] for r in rest):7.1f} "
                     f"us/step  {len(rest)} other methods")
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
