"""The loco-manipulation subcommands: `fetch` (walk to a stance, then reach a world target), `push`
(push recovery by stepping) and the loco-manipulation suite of `reproduce --suite loco|all`. Like `commands`, each builds a
Scenario, calls the diagrams and prints or writes the outcome.
"""

from pathlib import Path

import numpy as np

from locosoil.diagrams.cli.commands import _scenario, _write_json
from locosoil.models.errors import ParameterError


def PrintFetch(r) -> None:
    """The fetch outcome, in a few lines."""
    err = np.array(r.error_abs) * 1e3
    st = r.stance_pose
    print(f"fetch on {r.terrain}: target {np.round(r.target, 4).tolist()} m; turned {r.turn_deg:+.1f} deg, walked "
          f"{r.distance_walked:.3f} m; {r.duration:g} s at h = {r.sim_step * 1e3:g} ms, real-time factor "
          f"{r.realtime_factor:.2f}")
    print(f"  stance planned ({st['planned'][0]:+.3f}, {st['planned'][1]:+.3f}) m, {st['planned'][2]:+.1f} deg; "
          f"reached ({st['actual'][0]:+.3f}, {st['actual'][1]:+.3f}) m, {st['actual'][2]:+.1f} deg")
    t = "never" if r.time_to_target is None else f"{r.time_to_target:.2f} s"
    print(f"  end effector {np.round(r.ee_final, 6).tolist()} m; error |x| {err[0]:.4f}  |y| {err[1]:.4f}  "
          f"|z| {err[2]:.4f} mm; time to target (5 mm) {t}")
    if r.target_rpy is not None:
        print(f"  gripper orientation {r.target_rpy} deg (roll, pitch, yaw): off by {r.orientation_error_deg:.4f} deg")
    print(f"  trunk tilt max {r.trunk_tilt_max_deg:.2f} deg, sinkage max {1e3 * r.sinkage_max:.2f} mm, foot slip "
          f"max {1e3 * r.foot_slip_max:.2f} mm; leg MPC {r.mpc_solve_ms_p50:.2f} / {r.mpc_solve_ms_p99:.2f} ms")
    print(f"  success: {r.success}" + (f" ({r.failure})" if r.failure else ""))


def cmd_fetch(args):
    from locosoil.diagrams.builders.fetch import PlanFetch, RunFetch
    from locosoil.diagrams.scenario.schema import Scenario

    from locosoil.diagrams.builders.closed_loop import ScenarioOrientation
    from locosoil.diagrams.builders.realistic_robot import ControllerGeometry
    from locosoil.diagrams.scenario.robot import ControllerModelError, ScenarioRobot

    scenario = _scenario(args, Scenario())
    plan = PlanFetch(args.target, ControllerGeometry(scenario), robot=ScenarioRobot(scenario),
                     R_WT=ScenarioOrientation(scenario, check=False),
                     model_error=ControllerModelError(scenario))  # refuses a target
    # it cannot fetch, before the run
    if args.duration is not None:  # the plan's duration, or longer (more time to settle)
        if not args.duration >= plan.reach_time + 0.5:
            raise ParameterError(f"--duration = {args.duration!r} is out of range: allowed at least "
                                 f"{plan.reach_time + 0.5:g} s (the reach starts at {plan.reach_time:g} s)")
        plan.duration = float(args.duration)
    s = _scenario(args, Scenario(duration=plan.duration))
    r, logs = RunFetch(s, plan)
    PrintFetch(r)
    _write_json(args.json, r.to_json())
    if args.plot:
        from locosoil.analysis.figures import plots
        from locosoil.analysis.figures.walking_plots import PlotFetch

        path = plots.SaveFigure(PlotFetch(logs, plan.target, plan.reach_time, f"fetch on {r.terrain}"),
                                Path(args.plot) / f"fetch_{r.terrain}.png")
        print(f"  wrote {path}")
    if args.html:
        from locosoil.diagrams.builders.replay import WriteReplay

        extra = {"robot": logs.get("robot")}
        if logs["footprints"] is not None:
            extra.update(footprints=logs["footprints"], foot_radius=logs["foot_radius"])
        path = WriteReplay(args.html, logs["times"], logs["state"], plan.target, r.terrain, logs["end_effector_position"],
                           **extra)
        print(f"  wrote {path}")
    return 0 if r.success else 1


def cmd_push(args):
    import math

    from locosoil.diagrams.builders.push_recovery import PUSH_TIME, RUN_AFTER_PUSH, PushRecoveryRun, PushScenario

    s = _scenario(args, PushScenario("sand", 50.0, 180.0))
    if args.impulse is not None:
        if not (math.isfinite(args.impulse) and args.impulse >= 0.0):
            raise ParameterError(f"--impulse = {args.impulse!r} is out of range: allowed a finite value >= 0 (N s)")
        s.push.impulse = float(args.impulse)
    if args.direction is not None:
        if not math.isfinite(args.direction):
            raise ParameterError(f"--direction = {args.direction!r} is out of range: allowed a finite angle (deg)")
        a = math.radians(args.direction)
        s.push.direction = [math.cos(a), math.sin(a), 0.0]
    if args.duration is None:
        s.duration = s.push.time + RUN_AFTER_PUSH
    if args.meshcat:
        raise ParameterError("--meshcat: push has no live view: allowed without it (write --json and look at it)")
    from locosoil.diagrams.scenario.schema import ValidateScenario

    ValidateScenario(s)  # the push's fields against their ranges, as set by the flags
    direction = math.degrees(math.atan2(s.push.direction[1], s.push.direction[0])) % 360.0
    r, _ = PushRecoveryRun(s.terrain, s.push.impulse, direction, stepping=not args.stand_only, scenario=s)
    how = "standing alone" if args.stand_only else "stepping when standing alone cannot hold it"
    print(f"push on {r.terrain}: {r.impulse:g} N s towards {r.direction_deg:g} deg at {s.push.time:g} s, {how}; "
          f"real-time factor {r.realtime_factor:.2f}")
    start = "no step" if r.step_start is None else f"steps from {1e3 * r.step_start:.0f} ms after the push"
    rest = "not at rest by the end" if r.rest_time is None else f"at rest {r.rest_time:.2f} s after the push"
    print(f"  {start}, {r.steps} lift-offs, {rest}; trunk moved {r.displacement:.3f} m (speed max "
          f"{r.trunk_speed_max:.2f} m/s), tilt max {r.trunk_tilt_max_deg:.2f} deg; gripper in the trunk frame "
          f"{1e3 * r.ee_deviation_max:.1f} mm max; leg MPC p99 {r.mpc_solve_ms_p99:.1f} ms")
    print(f"  held: {r.held}" + (f" ({r.failure})" if r.failure else ""))
    _write_json(args.json, r.to_json())
    return 0 if r.held else 1


def cmd_walk_matrix(args):
    from locosoil.diagrams.experiments.walk_matrix import RunWalkMatrix, WalkCases, WalkMatrixTable

    cases = WalkCases(courses=args.courses)
    names = [c.name for c in cases]
    for n in args.cases or ():
        if n not in names:
            raise ParameterError(f"--cases {n!r} is unknown: allowed {', '.join(names)}")
    if args.workers < 1:
        raise ParameterError(f"--workers = {args.workers} is out of range: allowed an integer >= 1")
    from locosoil.diagrams.scenario.realism import RealismPreset

    RealismPreset(args.realism)  # a wrong name: one line, exit 2
    chosen = [c for c in cases if not args.cases or c.name in args.cases]
    rows = RunWalkMatrix(chosen, args.workers, args.out, realism=args.realism, adapt=args.adapt != "off")
    print(WalkMatrixTable(rows))
    print(f"wrote {args.out}/walk_matrix.json and walk_matrix.md")
    return 0 if all(r.get("meets_targets") for r in rows) else 1


def cmd_soil_estimation(args):
    from locosoil.diagrams.experiments.soil_learning import PARTS, RunSoilLearning
    from locosoil.diagrams.experiments.soil_learning_report import AdaptTable, ChangeTable, SoilTable

    for part in args.parts:
        if part not in PARTS:
            raise ParameterError(f"--parts {part!r} is unknown: allowed {', '.join(PARTS)}")
    if args.workers < 1:
        raise ParameterError(f"--workers = {args.workers} is out of range: allowed an integer >= 1")
    rows = RunSoilLearning(args.parts, args.workers, args.out)
    for table in (SoilTable(rows), ChangeTable(rows), AdaptTable(rows)):
        if len(table) > 2:
            print("\n".join(table))
    print(f"wrote {args.out}/soil_estimation.json and soil_estimation.md")
    return 0 if all(r.get("meets_targets", True) and "error" not in r for r in rows) else 1


def ReportLoco(rows, out) -> list:
    """Writes table_loco.csv/.md, prints the suite's lines; returns the written paths."""
    from locosoil.diagrams.experiments.loco_suite import WriteLocoReport

    paths = WriteLocoReport(rows, out)
    print("loco-manipulation suite (score: a fetch's worst axis error, a hold's or carry's largest deviation):")
    for r in rows:
        if r.get("error"):
            print(f"  {r['case']:<22} ERROR {r['error']}")
            continue
        mark = "meets the target" if r["meets_target"] else ("within the bar" if r["success"] else "FAILED")
        print(f"  {r['case']:<22} {r['kind']:<6} {1e3 * r['score']:8.3f} mm (target {1e3 * r['target_m']:g}, bar "
              f"{1e3 * r['bar_m']:g}): {mark}" + (f" ({r['failure']})" if r.get("failure") else ""))
    return [str(paths["csv"]), str(paths["md"])]


def WriteIndex(out) -> Path:
    """results/index.html: every table, figure, replay and diagram in `out`, linked (figures as
    thumbnails), whatever suites have run there."""
    from locosoil.analysis.reports.loco_report import IndexHtml
    from locosoil.diagrams.experiments.reproduce import AtomicWrite

    out = Path(out)

    def rel(paths):
        return [(p.stem if p.parent != out else p.name, p.relative_to(out).as_posix()) for p in sorted(paths)]

    figures = sorted((out / "figures").glob("*.png"))
    loco = [p for p in figures if any(k in p.stem for k in ("_fetch", "_hold", "_carry"))]
    sections = [
        ("Tables", rel([p for p in out.glob("table_*") if p.suffix in (".md", ".csv")])),
        ("Loco-manipulation figures (path and footholds, end-effector error)", rel(loco)),
        ("Table III figures", rel([p for p in figures if p not in loco])),
        ("Replays (Meshcat, offline)", rel((out / "replays").glob("*.html"))),
        ("Diagram", rel([p for p in (out / "closed_loop.svg", out / "closed_loop.dot") if p.exists()])),
        ("Benchmarks and reports run into this directory (walk-matrix, margins, realism)",
         rel([p for p in (out / "walking" / "walk_matrix.md", out / "margins" / "margins.md",
                          out / "realism" / "realism.md") if p.exists()])),
    ]
    path = out / "index.html"
    AtomicWrite(path, IndexHtml("locosoil results", sections))
    return path


def cmd_realism(args):
    from locosoil.diagrams.experiments.realism_report import PARTS, RealismMarkdown, RunRealismReport, Tasks
    from locosoil.diagrams.experiments.table_iii import TableIIICaseNames

    for p in args.parts:
        if p not in PARTS:
            raise ParameterError(f"--parts {p!r} is unknown: allowed {', '.join(PARTS)}")
    if not 1 <= args.seeds <= 100:
        raise ParameterError(f"--seeds = {args.seeds} is out of range: allowed 1 to 100")
    if args.budget_case not in TableIIICaseNames():
        raise ParameterError(f"--budget-case {args.budget_case!r} is unknown: allowed {', '.join(TableIIICaseNames())}")
    if args.workers < 1:
        raise ParameterError(f"--workers = {args.workers} is out of range: allowed an integer >= 1")
    tasks = Tasks(args.parts, range(args.seeds), args.budget_case)
    print(f"realism report: {len(tasks)} runs, {args.workers} worker(s), into {args.out}/", flush=True)
    rows = RunRealismReport(tasks, args.workers, args.out)
    print(RealismMarkdown(rows))
    print(f"wrote {args.out}/realism.json and realism.md")
    return 0
