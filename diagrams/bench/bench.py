"""`RunBench`: what locosoil costs on this machine, measured side by side in one run.

Per soft terrain, at the step it uses (the paper's 0.5 ms), the real-time factor of simulating
`duration` s of
  (a) the plant alone with the PD baseline and no soil forces (the floor of what Drake costs:
      MultibodyPlant's discrete step plus one Python LeafSystem);
  (b) the station (plant + soil) with the PD baseline;
  (c) the full closed loop with both MPCs;
and, from (c)'s status logs, each MPC's solve time p50 / p99 / max. Also: the soil system's time
per step (its output and its update, alone, the actuation fixed), the OSF model's evaluation time,
the sweep throughput with 1 and 2 worker processes, and the peak memory of one case.
Timings are wall-clock (time.perf_counter); nothing here asserts on them. This machine's timings
vary by up to 2x between identical runs, so each real-time factor is the fastest of `repeats`.
"""

import dataclasses
import multiprocessing
import resource
import sys
import time

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from locosoil.analysis.outcome.metrics import percentile
from locosoil.diagrams.builders.closed_loop import DEFAULT_TARGET, FixScenarioInputs, MakeClosedLoop
from locosoil.diagrams.scenario.schema import PAPER_TIME_STEP, Scenario
from locosoil.diagrams.builders.stand import BuildStandingLoop
from locosoil.diagrams.builders.station import MakeStation
from locosoil.diagrams.bench.bench_side_by_side import FloorDiagram
from locosoil.models.robots.robot import AddRobot
from locosoil.models.soils.terrains import SOFT_TERRAINS

BEKKER_BENCH_SOILS = ("lete_sand", "dry_sand", "sandy_loam", "clayey_soil")  # the four
from locosoil.systems.soil.soil_contact_force import MOBILITY_REFRESH_STEPS
from locosoil.systems.control.joint_pd_controller import StaticBalance
from locosoil.systems.multibody.operational_space import TASK_FRAMES, CalcOperationalSpaceModel
from locosoil.systems.multibody.task_terms import CompiledTaskTerms


def _rtf(diagram, duration: float, scenario=None):
    """(real-time factor of AdvanceTo(duration), the simulator); Initialize not timed. A closed
    loop's inputs are fixed from `scenario`."""
    simulator = Simulator(diagram)
    if scenario is not None:
        FixScenarioInputs(diagram, simulator.get_mutable_context(), scenario)
    simulator.Initialize()
    t0 = time.perf_counter()
    simulator.AdvanceTo(duration)
    return duration / (time.perf_counter() - t0), simulator


def _best(make, repeats: int):
    """The fastest of `repeats` runs of make() -> (rtf, extra): this machine's timings vary by up to
    2x between identical runs (other tenants), and the fastest is the least disturbed."""
    return max((make() for _ in range(max(1, repeats))), key=lambda r: r[0])


def FloorRealtimeFactor(duration: float, time_step: float = PAPER_TIME_STEP, repeats: int = 1) -> float:
    """(a): the plant with the PD baseline, no soil system (the robot falls freely)."""
    return _best(lambda: (_FloorOnce(duration, time_step), None), repeats)[0]


def _FloorOnce(duration: float, time_step: float) -> float:
    return _rtf(FloorDiagram(time_step), duration)[0]


def StandRealtimeFactor(terrain: str, duration: float, repeats: int = 1, robot: str = "paper") -> float:
    """(b): station + PD baseline (the standing loop, with its loggers) of `robot` (a spec)."""
    def once():
        diagram, _, _ = BuildStandingLoop(Scenario(robot=robot, terrain=terrain, duration=duration))
        return _rtf(diagram, duration)[0], None
    return _best(once, repeats)[0]


def ClosedLoopFigures(terrain: str, duration: float, repeats: int = 1, robot: str = "paper") -> dict:
    """(c): the closed loop of `robot` (a spec) reaching its default target (ScenarioTarget); its RTF
    and the MPCs' solve times (ms), from the fastest of `repeats` runs."""
    def once():
        scenario = Scenario(robot=robot, terrain=terrain, duration=duration)
        diagram, _, loggers = MakeClosedLoop(scenario)
        rtf, simulator = _rtf(diagram, duration, scenario)
        return rtf, (simulator, loggers)
    rtf, (simulator, loggers) = _best(once, repeats)
    root = simulator.get_context()
    out = {"realtime_factor": rtf}
    for name in ("leg", "arm"):
        log = loggers[f"{name}_status"].FindLog(root)
        ms = log.data()[1][log.sample_times() > 0]
        out[f"{name}_mpc_ms"] = {"p50": percentile(ms, 50), "p99": percentile(ms, 99),
                                 "max": float(ms.max()) if ms.size else float("nan")}
    return out


def SoilStepMicroseconds(terrain: str, steps: int = 3000, use_kernel: bool = True, ground=None) -> dict:
    """The soil system alone: what its per-step update computes (us; `StepValues`: the solution
    and the anchors after the step), the actuation fixed, on states near standing (each step a
    new state, so nothing is cached), plus the implicit scheme's mobility refresh amortized over
    its period. `use_kernel=False` times the plain-Python reference path instead; `ground`: a
    scenario's Ground (the robot put down on it)."""
    station, info = MakeStation(Scenario(terrain=terrain, ground=ground), soil_use_kernel=use_kernel,
                                allow_height_map=True)
    plant = station.GetSubsystemByName("plant")
    soil = station.GetSubsystemByName("soil")
    context = station.CreateDefaultContext()
    station.GetInputPort("actuation").FixValue(context, StaticBalance(plant, plant.CreateDefaultContext())[0])
    pc = plant.GetMyMutableContextFromRoot(context)
    sc = soil.GetMyContextFromRoot(context)
    x0 = plant.GetPositionsAndVelocities(pc)
    x0[6] -= 2e-4  # every foot 0.2 mm in the soil
    rng = np.random.default_rng(0)
    states = [x0 + 1e-6 * rng.standard_normal(len(x0)) * (np.arange(len(x0)) >= 4) for _ in range(64)]
    plant.SetPositionsAndVelocities(pc, x0)
    Simulator(station, context).Initialize()  # anchors and the implicit scheme's mobility
    context.SetTime(info.time_step)  # not a refresh tick: the update is the per-step path
    forces = soil.GetOutputPort("generalized_forces")

    def loop(work: bool) -> float:
        t0 = time.perf_counter()
        for k in range(steps):
            plant.SetPositionsAndVelocities(pc, states[k % 64])
            if work:
                if use_kernel:
                    soil.StepValues(sc)
                else:
                    forces.Eval(sc)
                    soil.NextAnchors(sc)
        return time.perf_counter() - t0

    base = min(loop(False) for _ in range(3))
    full = min(loop(True) for _ in range(3))
    per_step = (full - base) / steps * 1e6
    t0 = time.perf_counter()
    n_refresh = 200
    for k in range(n_refresh):
        soil.CalcMobility(states[k % 64])
    refresh = (time.perf_counter() - t0) / n_refresh * 1e6
    amortized = refresh / soil.mobility_refresh_steps if info.scheme == "implicit" else 0.0
    return {"per_step_us": per_step, "mobility_refresh_us": refresh, "with_refresh_us": per_step + amortized}


def BenchGround():
    """The bench's ground map: a 10 deg slope from x = -3 m (the robot stands on it) and a loose clay
    patch under the rear feet."""
    from locosoil.diagrams.scenario.ground import Ground, GroundHeight, Patch, Slope

    return Ground(height=GroundHeight(slope=Slope(grade_deg=10.0, start=[-3.0, 0.0])),
                  patches=[Patch(soil="loose_clay", x=[-5.0, -0.1], y=[-5.0, 5.0])])


def OsfMicroseconds(repeats: int = 300, compiled: bool = False) -> float:
    """One CalcOperationalSpaceModel (eqs. 5-10: M, C, G, the task Jacobians, Lambda, ...) at the
    standing pose with the feet and end effector as tasks (us); `compiled`: from the compiled
    tree (systems/multibody/task_terms.py, as the MPCs evaluate it), else through the plant."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.0), builder)
    AddRobot(plant)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    plant.SetVelocities(ctx, 0.01 * np.ones(plant.num_velocities()))
    tree = CompiledTaskTerms(plant, TASK_FRAMES) if compiled else None
    CalcOperationalSpaceModel(plant, ctx, tree=tree)
    t0 = time.perf_counter()
    for _ in range(repeats):
        CalcOperationalSpaceModel(plant, ctx, tree=tree)
    return (time.perf_counter() - t0) / repeats * 1e6


def _warm_worker() -> float:
    """Imports and builds what a case needs, once per worker process; returns its time (s)."""
    t0 = time.perf_counter()
    MakeClosedLoop(Scenario(terrain="sand", duration=0.1))
    return time.perf_counter() - t0


def SweepThroughput(workers: int, cases: int, duration: float) -> dict:
    """Sweep throughput on a pool of `workers` spawned processes (one worker is a pool too):
    `cases` reach cases of `duration` s (no figures or replays). The pool is started and each
    worker warmed (imports, one diagram build) before the clock starts, so the figure is the
    sweep's steady rate; the start-up is reported beside it.

    Returns:
        {"cases_per_minute": ..., "startup_s": ...}
    """
    import concurrent.futures
    import tempfile

    from locosoil.diagrams.experiments.reproduce import RunCase, SingleThreadedChildren
    from locosoil.diagrams.experiments.table_iii import RandomCases

    todo = RandomCases(cases, seed=0, terrains=("sand",), defaults=Scenario(duration=duration))
    ctx = multiprocessing.get_context("spawn")
    t0 = time.perf_counter()
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool, \
            tempfile.TemporaryDirectory() as out:
        # One warm-up per worker: a barrier of `workers` tasks that each take a while.
        with SingleThreadedChildren():
            for f in [pool.submit(_warm_worker_barrier) for _ in range(workers)]:
                f.result()
        startup = time.perf_counter() - t0
        t1 = time.perf_counter()
        futures = [pool.submit(RunCase, c, out, False, False) for c in todo]
        for f in futures:
            f.result()
        wall = time.perf_counter() - t1
    return {"cases_per_minute": 60.0 * cases / wall, "startup_s": startup}


def _warm_worker_barrier() -> float:
    # Long enough (> the pool's dispatch) that every worker takes one of the n warm-up tasks.
    took = _warm_worker()
    time.sleep(0.5)
    return took


def _case_peak_memory(duration, queue):
    from locosoil.diagrams.builders.closed_loop import RunReach

    RunReach(Scenario(terrain="sand", duration=duration, target=list(DEFAULT_TARGET)))
    queue.put(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)  # kB -> MB (Linux)


def CasePeakMemoryMB(duration: float) -> float:
    """Peak resident memory (MB) of a fresh process that runs one reach case."""
    from locosoil.diagrams.experiments.reproduce import SingleThreadedChildren

    ctx = multiprocessing.get_context("spawn")
    queue = ctx.Queue()
    p = ctx.Process(target=_case_peak_memory, args=(duration, queue))
    with SingleThreadedChildren():
        p.start()
    mb = queue.get()
    p.join()
    return mb


@dataclasses.dataclass
class BenchConfig:
    duration: float = 3.0  # s simulated per RTF figure
    terrains: tuple = SOFT_TERRAINS
    sweep_cases: int = 8  # cases per throughput figure
    sweep_duration: float = 2.0  # s per sweep case
    soil_steps: int = 3000
    repeats: int = 2  # RTF figures: the fastest of this many runs
    profile: bool = False  # also the per-method profiles of the reach and the walking trot (bench_profile)
    solvers: bool = False  # also the solver comparison on the walking leg MPC's QPs (bench_solvers)
    robots: tuple = ()  # also the standing and reach loops' RTF on sand of these robots, beside the paper's


def RunBench(config: BenchConfig = BenchConfig(), stream=None) -> dict:
    """All the figures; a dict ready for JSON. Progress notes go to `stream` (default stderr)."""
    stream = stream or sys.stderr

    def note(msg):
        stream.write(msg + "\n")
        stream.flush()

    out = {"time_step": PAPER_TIME_STEP, "duration": config.duration, "terrains": {}}
    note("floor (a): plant + PD, no soil ...")
    out["floor_realtime_factor"] = FloorRealtimeFactor(config.duration, repeats=config.repeats)
    out["repeats"] = config.repeats
    note("peer floor: MuJoCo, same robot, 4 point feet, position PD ...")
    from locosoil.diagrams.bench.bench_mujoco import MujocoFloor

    out["mujoco"] = MujocoFloor(config.duration, config.repeats)  # None without the `bench` extra
    for t in config.terrains:
        note(f"{t}: station + PD (b), closed loop (c), soil step ...")
        # the floor beside the row (the machine's speed drifts within a run: bench_solvers.WalkingRows)
        row = {"floor_realtime_factor": FloorRealtimeFactor(config.duration, repeats=config.repeats)}
        row["stand_realtime_factor"] = StandRealtimeFactor(t, config.duration, config.repeats)
        row.update({f"closed_loop_{k}" if k == "realtime_factor" else k: v
                    for k, v in ClosedLoopFigures(t, config.duration, config.repeats).items()})
        row["soil_step_us"] = SoilStepMicroseconds(t, config.soil_steps)
        if t == config.terrains[0]:  # the plain-Python reference path, for the kernel's speed-up
            row["soil_step_reference_us"] = SoilStepMicroseconds(t, max(300, config.soil_steps // 5), use_kernel=False)
        row["stand_over_floor"] = row["stand_realtime_factor"] / row["floor_realtime_factor"]
        row["closed_loop_over_floor"] = row["closed_loop_realtime_factor"] / row["floor_realtime_factor"]
        out["terrains"][t] = row
    note("bekker soils: soil step ...")
    out["bekker_soil_step_us"] = {t: SoilStepMicroseconds(t, config.soil_steps) for t in BEKKER_BENCH_SOILS}
    note("sand on a ground map (a 10 deg slope and a loose clay patch): soil step, beside flat ...")
    out["soil_step_ground_us"] = {"flat": SoilStepMicroseconds("sand", config.soil_steps),
                                  "map": SoilStepMicroseconds("sand", config.soil_steps, ground=BenchGround())}
    note("OSF model, MPC ticks against their budget ...")
    out["osf_model_us"] = OsfMicroseconds()
    out["osf_model_compiled_us"] = OsfMicroseconds(compiled=True)
    from locosoil.diagrams.bench.bench_profile import ProfileLoop, TickMicroseconds
    from locosoil.diagrams.bench.bench_solvers import CompareSolvers, WalkingRows

    out["ticks"] = TickMicroseconds(config.terrains[0] if config.terrains else "sand")
    note("walking: trot, pace and walk on sand ...")
    out["walking"] = WalkingRows(max(config.duration, 1.5), config.repeats)
    if config.solvers:
        note("solvers: the walking leg MPC's QPs of a trot on sand, solved by each ...")
        out["solvers"] = CompareSolvers(max(config.duration, 1.5))
    if config.robots:
        note(f"robots: the standing loop and the reach loop on sand of paper, {', '.join(config.robots)} ...")
        out["robots"] = {r: {"stand_realtime_factor": StandRealtimeFactor("sand", config.duration, config.repeats, r),
                             "closed_loop": ClosedLoopFigures("sand", config.duration, config.repeats, r)} for r in
                         ("paper", *config.robots)}
    if config.profile:
        note("profile of a reach second and a walking trot's 2 s ...")
        out["profile"] = ProfileLoop("reach", config.terrains[0] if config.terrains else "sand")
        out["profile_walking"] = ProfileLoop("walking trot 0.5 m/s", "sand", duration=2.0)
    if config.sweep_cases > 0:
        note(f"sweep throughput, {config.sweep_cases} cases x {config.sweep_duration:g} s, 1 and 2 workers ...")
        # The fastest of `repeats` for each pool size, as for the real-time factors.
        one = max((SweepThroughput(1, config.sweep_cases, config.sweep_duration) for _ in range(config.repeats)),
                  key=lambda r: r["cases_per_minute"])
        two = max((SweepThroughput(2, config.sweep_cases, config.sweep_duration) for _ in range(config.repeats)),
                  key=lambda r: r["cases_per_minute"])
        out["sweep_cases_per_minute"] = {"1": one["cases_per_minute"], "2": two["cases_per_minute"],
                                         "speedup": two["cases_per_minute"] / one["cases_per_minute"]}
        out["sweep_pool_startup_s"] = {"1": one["startup_s"], "2": two["startup_s"]}
    note("peak memory of one case ...")
    out["case_peak_memory_mb"] = CasePeakMemoryMB(min(config.duration, 2.0))
    return out


def FormatBench(b: dict) -> str:
    """The benchmark's table."""
    mj = b.get("mujoco")
    peer = (f"MuJoCo {mj['version']} (same robot, 4 point feet, position PD, implicitfast): real-time factor "
            f"{mj['realtime_factor']:.2f}, {mj['step_us']:.1f} us/step"
            if mj else "MuJoCo peer floor: skipped (mujoco is not installed; pip install 'locosoil[bench]')")
    lines = [f"step {b['time_step'] * 1e3:g} ms, {b['duration']:g} s simulated per figure (fastest of "
             f"{b.get('repeats', 1)}); "
             f"(a) floor: plant + PD, no soil: real-time factor {b['floor_realtime_factor']:.2f}",
             f"peer floor: {peer}",
             f"{'terrain':<14}{'(a) here':>9}{'RTF (b)':>9}{'(b)/(a)':>9}{'RTF (c)':>9}{'(c)/(a)':>9}"
             f"{'leg MPC p50/p99/max ms':>25}{'arm MPC p50/p99/max ms':>25}{'soil us/step':>14}"]
    for t, r in b["terrains"].items():
        leg, arm = r["leg_mpc_ms"], r["arm_mpc_ms"]
        lines.append(
            f"{t:<14}{r.get('floor_realtime_factor', b['floor_realtime_factor']):>9.2f}"
            f"{r['stand_realtime_factor']:>9.2f}{r['stand_over_floor']:>9.2f}"
            f"{r['closed_loop_realtime_factor']:>9.2f}{r['closed_loop_over_floor']:>9.2f}"
            f"{leg['p50']:>9.3f} /{leg['p99']:>6.3f} /{leg['max']:>6.2f}"
            f"{arm['p50']:>9.3f} /{arm['p99']:>6.3f} /{arm['max']:>6.2f}"
            f"{r['soil_step_us']['with_refresh_us']:>14.1f}")
    first = next(iter(b["terrains"].values()), {})
    if "soil_step_reference_us" in first:
        ref = first["soil_step_reference_us"]
        lines.append(f"soil per step: kernel {first['soil_step_us']['per_step_us']:.1f} us, plain-Python reference "
                     f"{ref['per_step_us']:.1f} us; mobility refresh {first['soil_step_us']['mobility_refresh_us']:.0f} us "
                     f"every {MOBILITY_REFRESH_STEPS} steps")
    if b.get("bekker_soil_step_us"):
        lines.append("bekker soil per step (kernel, with its mobility refresh): " + ", ".join(
            f"{t} {r['with_refresh_us']:.1f} us" for t, r in b["bekker_soil_step_us"].items()))
    if b.get("soil_step_ground_us"):
        g = b["soil_step_ground_us"]
        lines.append(f"sand per step (kernel, with its refresh): flat {g['flat']['with_refresh_us']:.1f} us, on a ground map "
                     f"{g['map']['with_refresh_us']:.1f} us ({g['map']['with_refresh_us'] / g['flat']['with_refresh_us']:.2f}x)")
    lines.append(f"OSF model (eqs. 5-10, 5 tasks): {b['osf_model_us']:.0f} us per evaluation through the plant, "
                 f"{b.get('osf_model_compiled_us', float('nan')):.0f} us compiled (task_terms, as the MPCs)")
    if "walking" in b:
        from locosoil.diagrams.bench.bench_solvers import FormatWalking

        lines += FormatWalking(b["walking"], b["floor_realtime_factor"])
    if "solvers" in b:
        from locosoil.diagrams.bench.bench_solvers import FormatSolvers

        lines += FormatSolvers(b["solvers"])
    if "ticks" in b:
        k = b["ticks"]
        lines.append(f"controller tick (OSF + model + QP): leg {k['leg_tick_us']:.0f} us, arm {k['arm_tick_us']:.0f} us; "
                     f"budget a tenth of the period's plant work ({k['plant_step_us']:.1f} us/step): "
                     f"{k['tick_budget_us']:.0f} us; leg {k['leg_over_budget']:.1f}x, arm {k['arm_over_budget']:.1f}x it")
    if "sweep_cases_per_minute" in b:
        s = b["sweep_cases_per_minute"]
        st = b.get("sweep_pool_startup_s", {})
        lines.append(f"sweep (warm pool): {s['1']:.1f} cases/min with 1 worker, {s['2']:.1f} with 2: "
                     f"{s['speedup']:.2f}x; pool start-up {st.get('1', float('nan')):.1f} / "
                     f"{st.get('2', float('nan')):.1f} s")
    lines.append(f"peak memory of one case: {b['case_peak_memory_mb']:.0f} MB")
    if "robots" in b:
        floor = b["floor_realtime_factor"]
        lines.append("per robot on sand (of the paper robot's floor): " + "; ".join(
            f"{r} standing (b) {v['stand_realtime_factor']:.2f}x ({v['stand_realtime_factor'] / floor:.2f}), reach (c) "
            f"{v['closed_loop']['realtime_factor']:.2f}x ({v['closed_loop']['realtime_factor'] / floor:.2f}), leg MPC p50/"
            f"p99 {v['closed_loop']['leg_mpc_ms']['p50']:.2f}/{v['closed_loop']['leg_mpc_ms']['p99']:.2f} ms" for r, v in
            b["robots"].items()))
    if "profile" in b:
        from locosoil.diagrams.bench.bench_profile import FormatProfile

        lines.append(FormatProfile(b["profile"]))
        lines.append(FormatProfile(b["profile_walking"]))
    return "\n".join(lines)
