"""The loco-manipulation subcommands: `fetch` (walk to a stance, then reach a world target) and
the loco-manipulation suite of `reproduce --suite loco|all`. Like `commands`, each builds a
Scenario, calls the diagrams and prints or writes the outcome.
"""

from pathlib import Path

import numpy as np

from locosoil.diagrams.commands import _scenario, _write_json
from locosoil.models.terrains import ParameterError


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
    print(f"  trunk tilt max {r.trunk_tilt_max_deg:.2f} deg, sinkage max {1e3 * r.sinkage_max:.2f} mm, foot slip "
          f"max {1e3 * r.foot_slip_max:.2f} mm; leg MPC {r.mpc_solve_ms_p50:.2f} / {r.mpc_solve_ms_p99:.2f} ms")
    print(f"  success: {r.success}" + (f" ({r.failure})" if r.failure else ""))


def cmd_fetch(args):
    from locosoil.diagrams.fetch import PlanFetch, RunFetch
    from locosoil.diagrams.scenario import Scenario

    plan = PlanFetch(args.target)  # refuses a target it cannot fetch, before the run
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
        from locosoil.analysis import plots
        from locosoil.analysis.walking_plots import PlotFetch

        path = plots.SaveFigure(PlotFetch(logs, plan.target, plan.reach_time, f"fetch on {r.terrain}"),
                                Path(args.plot) / f"fetch_{r.terrain}.png")
        print(f"  wrote {path}")
    if args.html:
        from locosoil.diagrams.replay import WriteReplay

        extra = {}
        if logs["footprints"] is not None:
            extra = dict(footprints=logs["footprints"], foot_radius=logs["foot_radius"])
        path = WriteReplay(args.html, logs["times"], logs["state"], plan.target, r.terrain, logs["end_effector_position"],
                           **extra)
        print(f"  wrote {path}")
    return 0 if r.success else 1


def ReportLoco(rows, out) -> list:
    """Writes table_loco.csv/.md, prints the suite's lines; returns the written paths."""
    from locosoil.diagrams.loco_suite import WriteLocoReport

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
    from locosoil.analysis.loco_report import IndexHtml
    from locosoil.diagrams.reproduce import AtomicWrite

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
    ]
    path = out / "index.html"
    AtomicWrite(path, IndexHtml("locosoil results", sections))
    return path
