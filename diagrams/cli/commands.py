"""The `locosoil` subcommands: each builds a Scenario, calls the diagrams and prints or writes
the outcome. `locosoil.diagrams.cli.main` parses the command line and calls them.
"""

import json
import sys
import time
from pathlib import Path

import numpy as np

from locosoil.models.errors import ParameterError
from locosoil.models.robots.spec import DEFAULT_ROBOT

from locosoil.models.soils.terrains import TERRAIN_NAMES

STAND_DURATION = 2.0  # s, `stand`'s default when neither the scenario nor --duration sets one
REACH_DURATION = 5.0  # s, `reach`'s default (the paper's Table III runs)


def _scenario(args, defaults=None):
    """The run's Scenario: `defaults` (the command's), then --scenario-file/--scenario-name, then
    --scenario-text, then only the flags the user passed."""
    from locosoil.diagrams.scenario.schema import LoadScenario, Scenario, ValidateScenario

    if (args.scenario_file is None) != (args.scenario_name is None):
        raise ParameterError("--scenario-file and --scenario-name go together")
    s = LoadScenario(args.scenario_file, args.scenario_name, args.scenario_text, defaults=defaults or Scenario(),
                     validate=False)
    for flag, field in (("robot", "robot"), ("terrain", "terrain"), ("duration", "duration"), ("time_step", "time_step"),
                        ("soil_scheme", "soil_scheme"), ("realtime_rate", "realtime_rate"), ("payload", "payload"),
                        ("target_rpy", "target_rpy")):
        value = getattr(args, flag, None)
        if value is not None:
            setattr(s, field, value)
    if getattr(args, "ground", None) is not None:
        from locosoil.diagrams.scenario.ground import LoadGroundFile

        s.ground = LoadGroundFile(args.ground)
    if getattr(args, "meshcat", False):
        s.visualize = True
    if getattr(args, "target", None) is not None:
        s.target = list(args.target)
    ApplyRealismFlags(args, s)
    if getattr(args, "adapt", None) is not None:
        s.controller.adapt = args.adapt == "on"
    ValidateScenario(s)
    return s


def ApplyRealismFlags(args, s) -> None:
    """--realism NAME (the preset; the scenario's other realism fields kept) and --seed."""
    from locosoil.diagrams.scenario.realism import PRESETS

    name = getattr(args, "realism", None)
    if name is not None:
        if name not in PRESETS:
            raise ParameterError(f"--realism {name!r} is unknown: allowed {', '.join(PRESETS)}")
        s.realism.preset = name
    seed = getattr(args, "seed", None)
    if seed is not None:
        if seed < 0:
            raise ParameterError(f"--seed = {seed} is out of range: allowed an integer >= 0")
        s.random_seed = int(seed)


def _live_meshcat(scenario):
    """A Meshcat server for the live view (scenario.visualize), its URL printed; else None."""
    if not scenario.visualize:
        return None
    from pydrake.geometry import StartMeshcat

    meshcat = StartMeshcat()
    print(f"meshcat: {meshcat.web_url()} (live view at {scenario.realtime_rate:g}x real time)", flush=True)
    return meshcat


def _write_json(path, payload, provenance: bool = True):
    """Writes a JSON atomically; a dict outcome gets the code_version and git_commit that made it."""
    if path:
        from locosoil.diagrams.experiments.provenance import Provenance
        from locosoil.diagrams.experiments.reproduce import AtomicWrite

        payload = {**payload, **Provenance()} if provenance and isinstance(payload, dict) else payload
        AtomicWrite(Path(path), json.dumps(payload, indent=2))


def cmd_stand(args):
    from locosoil.diagrams.scenario.schema import Scenario
    from locosoil.diagrams.builders.stand import RunStand

    s = _scenario(args, Scenario(duration=STAND_DURATION))
    if not s.realism.is_ideal():
        raise ParameterError(f"--realism {s.realism.preset!r}: stand is the PD baseline on the exact state: allowed ideal")
    r = RunStand(s, meshcat=_live_meshcat(s))
    print(f"standing baseline of {r.robot} on {r.terrain}: {r.duration:g} s at h = {r.time_step * 1e3:g} ms "
          f"({r.scheme} soil), real-time factor {r.realtime_factor:.2f}")
    closed = "closed form (mm)" if r.soil_model == "bekker" else "load/K_N (mm)"
    print(f"{'foot':<13}{'load (N)':>10}{'sinkage (mm)':>14}{closed:>17}{'diff (%)':>10}")
    for leg in r.sinkage:
        meas, ana = r.sinkage[leg], r.sinkage_analytic[leg]
        diff = 100.0 * (meas - ana) / ana if ana > 0 else float("nan")
        print(f"{leg:<13}{r.foot_load[leg]:>10.1f}{meas * 1e3:>14.5f}{ana * 1e3:>17.5f}{diff:>10.3f}")
    print(f"trunk height {r.trunk_height:.5f} m (change {r.trunk_height_change * 1e3:+.4f} mm), "
          f"max tilt {r.trunk_tilt_max_deg:.4f} deg, max foot slip {r.foot_slip_max * 1e3:.4f} mm")
    if not r.success:
        print(f"stand failed: {r.failure}")
    _write_json(args.json, r.to_json())
    return 0 if r.success else 1


def cmd_reach(args):
    from locosoil.diagrams.builders.closed_loop import RunReach, ScenarioTarget
    from locosoil.diagrams.scenario.schema import Scenario

    s = _scenario(args, Scenario(duration=REACH_DURATION))  # no target: the robot's default (ScenarioTarget)
    ScenarioTarget(s)  # refuses an unreachable target before the run
    meshcat = _live_meshcat(s)
    if args.html:
        if meshcat is None:
            from pydrake.geometry import StartMeshcat

            meshcat = StartMeshcat()
        meshcat.StartRecording(set_visualizations_while_recording=s.visualize)
    r, _ = RunReach(s, meshcat=meshcat)
    if meshcat is not None:
        meshcat.StopRecording()
        meshcat.PublishRecording()
        Path(args.html).parent.mkdir(parents=True, exist_ok=True)
        Path(args.html).write_text(meshcat.StaticHtml())
    err = np.array(r.error_abs) * 1e3
    print(f"reach on {r.terrain}: target {np.round(r.target, 4).tolist()} m, {r.duration:g} s at "
          f"h = {r.sim_step * 1e3:g} ms, real-time factor {r.realtime_factor:.2f}")
    print(f"  end effector {np.round(r.ee_final, 6).tolist()} m; steady-state error "
          f"|x| {err[0]:.4f}  |y| {err[1]:.4f}  |z| {err[2]:.4f} mm (norm {r.error_norm * 1e3:.4f} mm)")
    if r.target_rpy is not None:
        print(f"  gripper orientation {r.target_rpy} deg (roll, pitch, yaw): off by {r.orientation_error_deg:.4f} deg")
    settle = "never" if r.settle_time is None or not np.isfinite(r.settle_time) else f"{r.settle_time:.3f} s"
    print(f"  settle (5 mm) {settle}; trunk tilt max {r.trunk_tilt_max_deg:.3f} deg, height change "
          f"{r.trunk_height_change * 1e3:+.3f} mm; foot slip max {r.foot_slip_max * 1e3:.4f} mm; "
          f"sinkage max {r.sinkage_max * 1e3:.4f} mm")
    print(f"  leg MPC solve {r.mpc_solve_ms_p50:.2f} / {r.mpc_solve_ms_p99:.2f} ms (p50 / p99), arm MPC "
          f"{r.arm_mpc_solve_ms_p50:.3f} / {r.arm_mpc_solve_ms_p99:.3f} ms; fallbacks {r.mpc_fallbacks}; "
          f"ticks at a torque limit {r.saturation_ticks}")
    if r.mpc_fallbacks:
        print(f"  warning: {r.mpc_fallbacks} MPC solve(s) failed and took the shifted previous plan, "
              f"the first at t = {r.first_fallback_time:.3f} s")
    print(f"  success: {r.success}" + (f" ({r.failure})" if r.failure else ""))
    _write_json(args.json, r.to_json())
    return 0 if r.failure is None else 1


def cmd_walk(args):
    from locosoil.diagrams.cli import walk_outputs
    from locosoil.diagrams.scenario.schema import Scenario
    from locosoil.diagrams.builders.walking import RunWalk, WalkPlan

    if getattr(args, "course", None) is not None:
        from locosoil.diagrams.experiments.courses import RunCourse

        if args.distance is not None or args.duration is not None or args.ground is not None:
            raise ParameterError("--course sets the route and the ground: allowed no --distance, --duration or --ground")
        d, logs = RunCourse(args.course, scenario=_scenario(args))
        from locosoil.diagrams.builders.walking import WalkResult

        r = WalkResult(**{f: d[f] for f in WalkResult.__dataclass_fields__})
        print(f"course {args.course}: {d['description']}")
        for g in d["legs"]:
            print(f"  leg at {g['speed']:g} m/s: mean speed {g['mean_speed']:.3f} m/s ({100 * g['speed_error']:+.1f} %)")
        print(f"  swing feet striking a step's edge: {d['edge_strikes']}; meets the course's targets: {d['meets_targets']}")
    else:
        if (args.distance is None) == (args.duration is None):
            raise ParameterError("give one of --distance (m) and --duration (s), or a --course")
        walk, total = WalkPlan(args.gait, args.speed, args.lateral, args.yaw_rate, args.distance, args.duration,
                               hold=args.hold_ee)
        s = _scenario(args, Scenario(duration=total))
        s.duration = total
        r, logs = RunWalk(s, walk)
        d = r.to_json()
    print(f"{r.gait} on {r.terrain}: command {r.command['speed']:g} m/s forward, {r.command['lateral']:g} m/s "
          f"lateral, {r.command['yaw_rate']:g} rad/s; {r.duration:g} s at h = {r.sim_step * 1e3:g} ms, "
          f"real-time factor {r.realtime_factor:.2f}")
    print(f"  travelled {r.distance_travelled:.3f} m, mean speed {r.mean_speed:.3f} m/s (error "
          f"{100 * r.speed_error:+.1f} %), heading error {r.heading_error_deg:+.2f} deg, trunk height rms "
          f"{1e3 * r.trunk_height_rms_error:.1f} mm, tilt max {r.trunk_tilt_max_deg:.2f} deg")
    print(f"  foot slip max {1e3 * r.foot_slip_max:.2f} mm per stance, sinkage max {1e3 * r.sinkage_max:.3f} mm, "
          f"touchdown timing |actual - planned| p50 {r.touchdown_timing_error_ms['p50']:.0f} / p99 "
          f"{r.touchdown_timing_error_ms['p99']:.0f} ms; leg MPC {r.mpc_solve_ms_p50:.2f} / {r.mpc_solve_ms_p99:.2f} ms")
    print(f"  gripper held in the {r.ee_frame} frame: deviation max {1e3 * r.ee_deviation_max:.2f} mm, rms "
          f"{1e3 * r.ee_deviation_rms:.2f} mm, rotation max {r.ee_orientation_deviation_max_deg:.2f} deg")
    for g in r.regions or ():
        print(f"  on {g['soil']} (region {g['region']}): {g['distance']:.2f} m at {g['mean_speed']:.3f} m/s "
              f"({100 * g['speed_error']:+.1f} %), slip max {1e3 * g['slip_max']:.1f} mm, sinkage max "
              f"{1e3 * g['sinkage_max']:.2f} mm")
    walk_outputs.PrintSoilEstimate(r)
    print(f"  success: {r.success}" + (f" ({r.failure})" if r.failure else ""))
    _write_json(args.json, d)
    if args.logs:
        print(f"  wrote {walk_outputs.SaveWalkLogs(args.logs, logs)}")
    if args.plot:
        print(f"  wrote {walk_outputs.SaveSoilEstimatePlot(r, logs, args.plot)}")
        from locosoil.analysis.figures import plots
        from locosoil.analysis.figures.walking_plots import PlotWalk

        path = plots.SaveFigure(PlotWalk(logs, logs["schedule"], r.command["speed"], f"{r.gait} on {r.terrain}"),
                                Path(args.plot) / f"walk_{r.gait}_{r.terrain}.png")
        if logs["footprints"] is not None:
            from locosoil.analysis.figures.walking_plots import PlotFootprints

            fp = plots.SaveFigure(PlotFootprints(logs["footprints"], logs["foot_radius"], logs["state"][4:6],
                                                 f"footprints after the {r.gait} on {r.terrain}"),
                                  Path(args.plot) / f"footprints_{r.gait}_{r.terrain}.png")
            print(f"  wrote {fp}")
        print(f"  wrote {path}")
    if args.html:
        from locosoil.diagrams.builders.replay import WriteReplay

        extra = {"ground": logs["ground"], "robot": logs.get("robot")}
        if logs["footprints"] is not None:
            extra.update(footprints=logs["footprints"], foot_radius=logs["foot_radius"])
        print(f"  wrote {WriteReplay(args.html, logs['times'], logs['state'], terrain=r.terrain, **extra)}")
    return 0 if r.success and d.get("meets_targets", True) else 1


def cmd_reproduce(args):
    import dataclasses

    from locosoil.analysis.reports.report import TerminalTable, WorstCase
    from locosoil.diagrams.cli import commands_loco
    from locosoil.diagrams.experiments import reproduce
    from locosoil.diagrams.experiments.loco_suite import LocoCases, RunAnyCase
    from locosoil.diagrams.scenario.schema import Scenario, ValidateScenario
    from locosoil.diagrams.experiments.table_iii import CASE_DURATION, RandomCases, TableIIICases

    if args.random_targets < 0:
        raise ParameterError(f"--random-targets = {args.random_targets} is out of range: allowed an integer >= 0")
    if args.workers is not None and args.workers < 1:
        raise ParameterError(f"--workers = {args.workers} is out of range: allowed an integer >= 1")
    suite = getattr(args, "suite", "table3")
    cases = []
    robot = getattr(args, "robot", None)
    if robot not in (None, DEFAULT_ROBOT):
        from locosoil.diagrams.experiments.table_iii import RobotReproductionCases

        defaults = Scenario()
        if getattr(args, "realism", None) not in (None, "ideal"):
            ApplyRealismFlags(args, defaults)  # the realism and its seed (--seed)
        cases = RobotReproductionCases(robot, suite, args.random_targets, defaults, args.duration)
    elif suite != "loco":
        defaults = Scenario(duration=args.duration if args.duration is not None else CASE_DURATION)
        if getattr(args, "realism", None) not in (None, "ideal"):
            ApplyRealismFlags(args, defaults)  # the realism and its seed (--seed)
        ValidateScenario(defaults)
        cases = TableIIICases(defaults)
        if args.duration is not None:
            cases = [dataclasses.replace(c, scenario=dataclasses.replace(c.scenario, duration=args.duration))
                     for c in cases]
        cases += RandomCases(args.random_targets, args.seed, defaults=defaults)
    if suite != "table3" and robot in (None, DEFAULT_ROBOT):  # (another robot's: RobotReproductionCases's)
        cases = LocoCases() + cases  # the longer runs first: the pool ends together
    if args.cases:
        known = [c.name for c in cases]
        bad = [n for n in args.cases if n not in known]
        if bad:
            raise ParameterError(f"--cases {bad[0]!r} is unknown: allowed {', '.join(known)}")
        cases = [c for c in cases if c.name in args.cases]
    out = Path(args.out)
    workers = args.workers or reproduce.DefaultWorkers(len(cases))
    what = {"table3": "Table III", "loco": "the loco-manipulation suite", "all": "Table III and the loco-manipulation suite"}
    who = f" of robot {robot}" if robot not in (None, DEFAULT_ROBOT) else ""
    print(f"reproducing {what[suite]}{who}: {len(cases)} cases, {workers} worker(s), into {out}/", flush=True)
    t0 = time.perf_counter()
    try:
        rows = reproduce.RunCases(cases, out, workers, replay=not args.no_replay, resume=not args.no_resume,
                                  runner=RunAnyCase)
    except KeyboardInterrupt:
        done = sum(1 for c in cases if reproduce.LoadFinished(out, c) is not None)
        sys.stderr.write(f"locosoil: interrupted: {done} of {len(cases)} cases are finished in {out}/cases; "
                         f"run the same command again to resume\n")
        return 130
    loco = [r for r in rows if r.get("task")]
    rows = [r for r in rows if not r.get("task")]
    wrote = []
    if rows:
        paths = reproduce.WriteReport(rows, out)
        wrote += [str(paths["csv"]), str(paths["md"])]
        print(TerminalTable([r for r in rows if not r.get("error")]))
        worst = WorstCase([r for r in rows if not r.get("error")])
        if worst is not None:
            axis = "xyz"[max(range(3), key=lambda i: worst["error_abs"][i])]
            print(f"worst case: {worst['case']}, {1e3 * max(worst['error_abs']):.2e} mm on {axis}")
    if loco:
        wrote += commands_loco.ReportLoco(loco, out)
    svg = reproduce.WriteDiagramSvg(out, Scenario(robot=robot) if robot not in (None, DEFAULT_ROBOT) else Scenario())
    wrote.append(str(commands_loco.WriteIndex(out)))
    failed = [r["case"] for r in rows + loco if not r["success"]]
    print(f"{len(rows) + len(loco) - len(failed)} of {len(rows) + len(loco)} cases succeeded"
          + (f"; failed: {', '.join(failed)}" if failed else "")
          + f" ({time.perf_counter() - t0:.0f} s)")
    print(f"wrote {', '.join(wrote)}, {out}/figures/, "
          + ("" if args.no_replay else f"{out}/replays/, ")
          + (f"{svg}" if svg else f"{out}/closed_loop.dot (no Graphviz `dot` here: no SVG)"))
    return 0 if not failed else 1


def cmd_sweep(args):
    from locosoil.diagrams.experiments.sweep import RunSweep, SummaryText, SweepCases

    if args.random_targets < 1:
        raise ParameterError(f"--random-targets = {args.random_targets} is out of range: allowed an integer >= 1")
    if args.seed < 0:
        raise ParameterError(f"--seed = {args.seed} is out of range: allowed an integer >= 0")
    if args.workers < 1:
        raise ParameterError(f"--workers = {args.workers} is out of range: allowed an integer >= 1")
    if not (np.isfinite(args.duration) and 0 < args.duration <= 60):
        raise ParameterError(f"--duration = {args.duration} is out of range: allowed (0, 60] s")
    cases = SweepCases(args.terrains, args.random_targets, args.seed, args.push or (), args.payload or (),
                       args.noise or (), args.duration, realism=args.realism or "ideal")
    where = args.scheduler or (f"a local {args.executor} pool" if args.executor == "process" else "a LocalCluster")
    print(f"sweep: {len(cases)} cases on {where} of {args.workers} worker(s), into {args.out}/", flush=True)
    try:
        rows, summary = RunSweep(cases, args.out, args.executor, args.workers, args.scheduler,
                                 resume=not args.no_resume, figures=args.figures)
    except KeyboardInterrupt:
        sys.stderr.write(f"locosoil: interrupted: finished cases are kept in {args.out}/cases; "
                         f"run the same command again to resume\n")
        return 130
    print(SummaryText(summary))
    print(f"wrote {args.out}/sweep.csv, sweep_summary.json, sweep_summary.md, figures/sweep_errors.png")
    return 0


def cmd_margins(args):
    from locosoil.diagrams.experiments.margins import SEARCHES, MarginsTable, RunMargins

    for t in args.terrains:
        if t not in TERRAIN_NAMES:
            raise ParameterError(f"--terrains {t!r} is unknown: allowed {', '.join(TERRAIN_NAMES)}")
    for k in args.kinds:
        if k not in SEARCHES:
            raise ParameterError(f"--kinds {k!r} is unknown: allowed {', '.join(SEARCHES)}")
    if not 0 <= args.iterations <= 20:
        raise ParameterError(f"--iterations = {args.iterations} is out of range: allowed 0 to 20")
    if args.workers < 1:
        raise ParameterError(f"--workers = {args.workers} is out of range: allowed an integer >= 1")
    results = RunMargins(args.terrains, args.kinds, args.iterations, args.duration, args.workers, args.out)
    print(MarginsTable(results))
    print(f"wrote {args.out}/margins.json and margins.md")
    return 0


def cmd_stability(args):
    from locosoil.analysis.reports.stability_report import StabilityText
    from locosoil.diagrams.experiments.stability import TerrainStability

    if args.terrain not in TERRAIN_NAMES:
        raise ParameterError(f"--terrain {args.terrain!r} is unknown: allowed {', '.join(TERRAIN_NAMES)} (a bekker "
                             "soil's plastic footprints are a hysteresis, with no linearization)")
    r = TerrainStability(args.terrain, sweeps=True, simulate=not args.no_simulation)
    print(StabilityText(r, args.modes))
    _write_json(args.json, r)
    if args.plot:
        from locosoil.analysis.figures import plots

        out = Path(args.plot)
        plots.SaveFigure(plots.PlotEigenvalues(r), out / f"eigenvalues_{args.terrain}.png")
        plots.SaveFigure(plots.PlotStabilitySweeps(r), out / f"sweeps_{args.terrain}.png")
        print(f"wrote {out}/eigenvalues_{args.terrain}.png and sweeps_{args.terrain}.png")
    return 0


def cmd_bench(args):
    from locosoil.diagrams.bench.bench import BenchConfig, FormatBench, RunBench
    from locosoil.models.soils.terrains import SOFT_TERRAINS

    if not (np.isfinite(args.duration) and args.duration > 0):
        raise ParameterError(f"--duration = {args.duration} is out of range: allowed a finite value > 0 (s)")
    if args.sweep_cases < 0:
        raise ParameterError(f"--sweep-cases = {args.sweep_cases} is out of range: allowed an integer >= 0")
    terrains = tuple(args.terrains or SOFT_TERRAINS)
    for t in terrains:
        if t not in TERRAIN_NAMES:
            raise ParameterError(f"--terrains {t!r} is unknown: allowed {', '.join(TERRAIN_NAMES)}")
    if args.repeats < 1:
        raise ParameterError(f"--repeats = {args.repeats} is out of range: allowed an integer >= 1")
    config = BenchConfig(duration=args.duration, terrains=terrains, sweep_cases=args.sweep_cases,
                         sweep_duration=min(2.0, args.duration), soil_steps=args.soil_steps, repeats=args.repeats,
                         profile=args.profile, solvers=args.solvers, robots=tuple(args.robot or ()))
    result = RunBench(config)
    print(FormatBench(result))
    _write_json(args.json, result)
    return 0


def cmd_demo(args):
    """The main job on its built-in default: Table III and the loco-manipulation suite into
    results/, with results/index.html linking every table, figure and replay."""
    args.out, args.random_targets, args.seed, args.workers, args.suite = "results", 0, 0, None, "all"
    args.duration, args.cases, args.no_replay, args.no_resume = None, None, False, False
    return cmd_reproduce(args)
