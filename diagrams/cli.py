"""The `locosoil` command line. A thin layer: it builds a Scenario and calls the diagrams.

Subcommands: `terrains` (Table I), `stand` (the PD standing baseline), `reach` (one arm-reach case
with the whole-body MPC), `reproduce` (the paper's Table III, in parallel), `sweep` (Monte Carlo, resumable, process pool or Dask), `margins` (disturbance limits), `stability` (linearization and modes), `bench` (speed and memory figures), `demo` (the main job on
its built-in default: `reproduce` into results/). Bad input prints one
line naming the field and its allowed range, and exits with code 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

# Before numpy loads: one BLAS thread. locosoil's matrices are small and BLAS threads only
# contend with the sweep's worker processes (README, "Hot path"); a value the user set wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

from locosoil.models.terrains import SOFT_TERRAINS, TERRAIN_NAMES, ParameterError, terrain_row

EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, no usage dump
        sys.stderr.write(f"locosoil: error: {message}\n")
        raise SystemExit(EXIT_BAD_INPUT)


def _scenario_args(p: argparse.ArgumentParser, duration: float):
    p.add_argument("--terrain", default=None, help=f"one of {', '.join(TERRAIN_NAMES)}, or a YAML file")
    p.add_argument("--duration", type=float, default=duration, help="simulated seconds")
    p.add_argument("--time-step", type=float, default=None, help="plant step (s); default 0.5 ms")
    p.add_argument("--soil-scheme", default=None, choices=("implicit", "explicit"))
    p.add_argument("--scenario-file", default=None, help="YAML file of named scenarios")
    p.add_argument("--scenario-name", default=None, help="which scenario of --scenario-file")
    p.add_argument("--scenario-text", default="{}", help='inline YAML overrides, e.g. "{soil: {n: 1.2}}"')
    p.add_argument("--json", default=None, help="write the outcome as JSON here")


def _scenario(args):
    from locosoil.diagrams.scenario import LoadScenario, ValidateScenario

    if (args.scenario_file is None) != (args.scenario_name is None):
        raise ParameterError("--scenario-file and --scenario-name go together")
    s = LoadScenario(args.scenario_file, args.scenario_name, args.scenario_text)
    if args.terrain is not None:
        s.terrain = args.terrain
    s.duration = args.duration if args.duration is not None else s.duration
    if args.time_step is not None:
        s.time_step = args.time_step
    if args.soil_scheme is not None:
        s.soil_scheme = args.soil_scheme
    if getattr(args, "target", None) is not None:
        s.target = list(args.target)
    if hasattr(args, "target") and s.target is None:
        from locosoil.diagrams.closed_loop import DEFAULT_TARGET

        s.target = list(DEFAULT_TARGET)
    ValidateScenario(s)
    return s


def _write_json(path, payload):
    if path:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(str(path) + ".tmp")
        tmp.write_text(json.dumps(payload, indent=2))
        tmp.replace(path)


def cmd_terrains(args):
    print(f"{'terrain':<14}{'E (kN/m^2)':>18}{'K_N (N/m)':>12}{'B_N (N s/m)':>13}{'K_H (N/m)':>12}{'B_H (N s/m)':>13}")
    for name in TERRAIN_NAMES:
        r = terrain_row(name)
        e = r["youngs_modulus_min_kN_m2"]
        if r["youngs_modulus_max_kN_m2"] != e:
            e = f"{e}-{r['youngs_modulus_max_kN_m2']}"
        print(f"{name:<14}{e:>18}{float(r['K_N']):>12.3g}{float(r['B_N']):>13.3g}"
              f"{float(r['K_H']):>12.3g}{float(r['B_H']):>13.3g}")
    return 0


def cmd_stand(args):
    from locosoil.diagrams.stand import RunStand

    s = _scenario(args)
    r = RunStand(s)
    print(f"standing baseline on {r.terrain}: {r.duration:g} s at h = {r.time_step * 1e3:g} ms "
          f"({r.scheme} soil), real-time factor {r.realtime_factor:.2f}")
    print(f"{'foot':<13}{'load (N)':>10}{'sinkage (mm)':>14}{'load/K_N (mm)':>15}{'diff (%)':>10}")
    for leg in r.sinkage:
        meas, ana = r.sinkage[leg], r.sinkage_analytic[leg]
        diff = 100.0 * (meas - ana) / ana if ana > 0 else float("nan")
        print(f"{leg:<13}{r.foot_load[leg]:>10.1f}{meas * 1e3:>14.5f}{ana * 1e3:>15.5f}{diff:>10.3f}")
    print(f"trunk height {r.trunk_height:.5f} m (change {r.trunk_height_change * 1e3:+.4f} mm), "
          f"max tilt {r.trunk_tilt_max_deg:.4f} deg, max foot slip {r.foot_slip_max * 1e3:.4f} mm")
    _write_json(args.json, r.to_json())
    return 0 if r.finite else 1


def cmd_reach(args):
    from locosoil.diagrams.closed_loop import RunReach, check_reachable

    s = _scenario(args)
    check_reachable(s.target)
    meshcat = None
    if args.html:
        from pydrake.geometry import StartMeshcat

        meshcat = StartMeshcat()
        meshcat.StartRecording(set_visualizations_while_recording=False)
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


def cmd_reproduce(args):
    import dataclasses

    from locosoil.analysis.report import TerminalTable, WorstCase
    from locosoil.diagrams import reproduce
    from locosoil.diagrams.scenario import Scenario, ValidateScenario
    from locosoil.diagrams.table_iii import CASE_DURATION, RandomCases, TableIIICases

    if args.random_targets < 0:
        raise ParameterError(f"--random-targets = {args.random_targets} is out of range: allowed an integer >= 0")
    if args.workers is not None and args.workers < 1:
        raise ParameterError(f"--workers = {args.workers} is out of range: allowed an integer >= 1")
    defaults = Scenario(duration=args.duration if args.duration is not None else CASE_DURATION)
    ValidateScenario(defaults)
    cases = TableIIICases(defaults)
    if args.duration is not None:
        cases = [dataclasses.replace(c, scenario=dataclasses.replace(c.scenario, duration=args.duration))
                 for c in cases]
    cases += RandomCases(args.random_targets, args.seed, defaults=defaults)
    if args.cases:
        known = [c.name for c in cases]
        bad = [n for n in args.cases if n not in known]
        if bad:
            raise ParameterError(f"--cases {bad[0]!r} is unknown: allowed {', '.join(known)}")
        cases = [c for c in cases if c.name in args.cases]
    out = Path(args.out)
    workers = args.workers or reproduce.DefaultWorkers(len(cases))
    print(f"reproducing Table III: {len(cases)} cases, {workers} worker(s), into {out}/", flush=True)
    t0 = time.perf_counter()
    try:
        rows = reproduce.RunCases(cases, out, workers, replay=not args.no_replay, resume=not args.no_resume)
    except KeyboardInterrupt:
        done = sum(1 for c in cases if reproduce.LoadFinished(out, c) is not None)
        sys.stderr.write(f"locosoil: interrupted: {done} of {len(cases)} cases are finished in {out}/cases; "
                         f"run the same command again to resume\n")
        return 130
    paths = reproduce.WriteReport(rows, out)
    svg = reproduce.WriteDiagramSvg(out)
    print(TerminalTable([r for r in rows if not r.get("error")]))
    worst = WorstCase([r for r in rows if not r.get("error")])
    if worst is not None:
        axis = "xyz"[max(range(3), key=lambda i: worst["error_abs"][i])]
        print(f"worst case: {worst['case']}, {1e3 * max(worst['error_abs']):.2e} mm on {axis}")
    failed = [r["case"] for r in rows if not r["success"]]
    print(f"{len(rows) - len(failed)} of {len(rows)} cases succeeded"
          + (f"; failed: {', '.join(failed)}" if failed else "")
          + f" ({time.perf_counter() - t0:.0f} s)")
    print(f"wrote {paths['csv']}, {paths['md']}, {out}/figures/, "
          + ("" if args.no_replay else f"{out}/replays/, ")
          + (f"{svg}" if svg else f"{out}/closed_loop.dot (no Graphviz `dot` here: no SVG)"))
    return 0 if not failed else 1


def cmd_sweep(args):
    from locosoil.diagrams.sweep import RunSweep, SummaryText, SweepCases

    if args.random_targets < 1:
        raise ParameterError(f"--random-targets = {args.random_targets} is out of range: allowed an integer >= 1")
    if args.seed < 0:
        raise ParameterError(f"--seed = {args.seed} is out of range: allowed an integer >= 0")
    if args.workers < 1:
        raise ParameterError(f"--workers = {args.workers} is out of range: allowed an integer >= 1")
    if not (np.isfinite(args.duration) and 0 < args.duration <= 60):
        raise ParameterError(f"--duration = {args.duration} is out of range: allowed (0, 60] s")
    cases = SweepCases(args.terrains, args.random_targets, args.seed, args.push or (), args.payload or (),
                       args.noise or (), args.duration)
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
    from locosoil.diagrams.margins import SEARCHES, MarginsTable, RunMargins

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
    from locosoil.diagrams.stability import TerrainStability

    if args.terrain not in TERRAIN_NAMES:
        raise ParameterError(f"--terrain {args.terrain!r} is unknown: allowed {', '.join(TERRAIN_NAMES)}")
    r = TerrainStability(args.terrain, sweeps=True, simulate=not args.no_simulation)
    print(StabilityText(r, args.modes))
    _write_json(args.json, r)
    if args.plot:
        from locosoil.analysis import plots

        out = Path(args.plot)
        plots.SaveFigure(plots.PlotEigenvalues(r), out / f"eigenvalues_{args.terrain}.png")
        plots.SaveFigure(plots.PlotStabilitySweeps(r), out / f"sweeps_{args.terrain}.png")
        print(f"wrote {out}/eigenvalues_{args.terrain}.png and sweeps_{args.terrain}.png")
    return 0


def StabilityText(r: dict, n_modes: int = 8) -> str:
    """The modal table and the closed-loop figures of a TerrainStability result."""
    def states(md):
        return ", ".join(f"{n} {p:.2f}" for n, p in md["dominant_states"])

    lines = [f"stability on {r['terrain']}: station (plant + soil) linearized about standing, discrete, "
             f"h = {r['time_step'] * 1e3:g} ms (equilibrium residual {r['equilibrium_residual']:.1e} per step)",
             f"open loop (constant actuation), {n_modes} least stable of {len(r['open_loop_eigenvalues'])} modes:",
             f"  {'|z|':>9}{'f (Hz)':>10}{'zeta':>9}  dominant states (participation)"]
    for md in r["modes"][:n_modes]:
        z = complex(*md["eigenvalue"])
        lines.append(f"  {abs(z):>9.5f}{md['frequency_hz']:>10.3f}{md['damping_ratio']:>9.3f}  {states(md)}")
    lines.append("soil modes (fastest; the feet on the soil spring through knees and hips):")
    for md in r["soil_modes"]:
        z = complex(*md["eigenvalue"])
        lines.append(f"  {abs(z):>9.5f}{md['frequency_hz']:>10.1f}{md['damping_ratio']:>9.3f}  {states(md)}")
    rho, mpc, obs = r["closed_loop_spectral_radius"], r["mpc_loop_spectral_radius"], r["observer_eigenvalue"]
    lines.append(f"closed loop, each MPC on its model with its observer (T = {r['controller_period'] * 1e3:g} ms): "
                 f"spectral radius leg {rho['leg']:.4f}, arm {rho['arm']:.4f}")
    lines.append(f"  without the observers: leg {mpc['leg']:.4f}, arm {mpc['arm']:.4f}; observer modes "
                 f"leg {obs['leg']:.2f}, arm {obs['arm']:.2f}")
    lines.append(f"  controllable: leg {r['controllable']['leg']}, arm {r['controllable']['arm']}; observable: "
                 f"leg {r['observable']['leg']}, arm {r['observable']['arm']}")
    lines.append("  leg MPC (model soil: sand) on other grounds: " + ", ".join(
        f"{g} {v:.4f}" for g, v in r["leg_spectral_radius_on_ground"].items()))
    if "stiffness_sweep" in r:
        rows = r["stiffness_sweep"]["rows"]
        lines.append(f"model sweep, ground K 1e4-3.4e9 N/m: rho {min(x['spectral_radius'] for x in rows):.4f}-"
                     f"{max(x['spectral_radius'] for x in rows):.4f}; unstable below "
                     f"{r['stiffness_sweep']['unstable_below_K'] or 'none'}")
        rows = r["period_sweep"]["rows"]
        lines.append("model sweep, period (ms: leg rho / arm rho): " + ", ".join(
            f"{x['period'] * 1e3:g}: {x['leg_spectral_radius']:.3f}/{x['arm_spectral_radius']:.3f}" for x in rows)
            + f"; unstable from {r['period_sweep']['unstable_from_period'] or 'none'}")
    for key, label, unit in (("simulated_stiffness_sweep", "ground K", "N/m"), ("simulated_period_sweep", "period", "s")):
        if key in r:
            sw = r[key]
            lines.append(f"simulated closed loop vs {label} ({unit}; error decay per 20 ms, * = unstable): " + ", ".join(
                f"{x['value']:.3g}: {'-' if x['decay_per_tick'] is None else format(x['decay_per_tick'], '.3f')}"
                + ("" if x["stable"] else "*") for x in sw["rows"]))
            lines.append(f"  stable range {sw['stable_range']}; unstable at {sw['unstable_values'] or 'none'}")
    if "full_loop" in r:
        fl = r["full_loop"]
        lines.append(f"full closed loop, tick map linearized by finite differences of the simulator "
                     f"({fl['rows'][0]['states']} states, {fl['rows'][0]['neutral_modes']} neutral):")
        for x in fl["rows"]:
            flip = "-" if x["flip_eigenvalue"] is None else f"{x['flip_eigenvalue'][0]:.3f}"
            lines.append(f"  T = {x['period'] * 1e3:g} ms: spectral radius {x['spectral_radius']:.4f} "
                         f"({x['per_20ms']:.4f} per 20 ms), flip mode {flip}")
        lines.append(f"  unstable from {fl['unstable_from_period'] or 'none'} s")
    return "\n".join(lines)


def cmd_bench(args):
    from locosoil.diagrams.bench import BenchConfig, FormatBench, RunBench
    from locosoil.models.terrains import SOFT_TERRAINS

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
                         sweep_duration=min(2.0, args.duration), soil_steps=args.soil_steps, repeats=args.repeats)
    result = RunBench(config)
    print(FormatBench(result))
    _write_json(args.json, result)
    return 0


def cmd_demo(args):
    """The main job on its built-in default: the Table III reproduction into results/."""
    args.out, args.random_targets, args.seed, args.workers = "results", 0, 0, None
    args.duration, args.cases, args.no_replay, args.no_resume = None, None, False, False
    return cmd_reproduce(args)


def main(argv=None) -> int:
    parser = _Parser(prog="locosoil", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sub.add_parser("terrains", help="print the Table I catalogue").set_defaults(func=cmd_terrains)
    p = sub.add_parser("stand", help="PD standing baseline")
    _scenario_args(p, duration=2.0)
    p.set_defaults(func=cmd_stand)
    p = sub.add_parser("reach", help="one arm-reach case with the whole-body MPC")
    _scenario_args(p, duration=5.0)
    p.add_argument("--target", type=float, nargs=3, default=None, metavar=("X", "Y", "Z"),
                   help="end-effector target (m, world); default the paper's sand target 1")
    p.add_argument("--html", default=None, help="write a self-contained Meshcat replay here")
    p.set_defaults(func=cmd_reach)
    p = sub.add_parser("reproduce", help="the paper's Table III (and random targets) in parallel")
    p.add_argument("--out", default="results", help="output directory (default results/)")
    p.add_argument("--random-targets", type=int, default=0, help="random targets per terrain, beyond the paper's 3")
    p.add_argument("--seed", type=int, default=0, help="seed of the random targets")
    p.add_argument("--workers", type=int, default=None, help="parallel processes (default: one per core)")
    p.add_argument("--duration", type=float, default=None, help="simulated seconds per case (default 5)")
    p.add_argument("--cases", nargs="+", default=None, help="run only these cases (e.g. sand_1 gravel_2)")
    p.add_argument("--no-replay", action="store_true", help="skip the Meshcat HTML replays")
    p.add_argument("--no-resume", action="store_true", help="rerun cases already finished in --out")
    p.set_defaults(func=cmd_reproduce)
    p = sub.add_parser("sweep", help="Monte Carlo: random targets x terrains x disturbances, resumable")
    p.add_argument("--terrains", nargs="+", default=list(SOFT_TERRAINS), help="default: the four soft terrains")
    p.add_argument("--random-targets", type=int, default=10, help="random targets per terrain")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--push", type=float, nargs="+", default=None, metavar="N_S",
                   help="push impulses (N s) at 2.5 s, random horizontal direction per target")
    p.add_argument("--payload", type=float, nargs="+", default=None, metavar="KG", help="unknown payloads (kg)")
    p.add_argument("--noise", type=float, nargs="+", default=None, metavar="SIGMA",
                   help="state-noise sigmas (m, rad; m/s, rad/s)")
    p.add_argument("--duration", type=float, default=5.0, help="simulated seconds per case")
    p.add_argument("--out", default="results/sweep")
    p.add_argument("--executor", default="process", help="process (default) or dask")
    p.add_argument("--scheduler", default=None, help="a Dask scheduler address (default: a LocalCluster)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    p.add_argument("--figures", action="store_true", help="also write each case's figures")
    p.add_argument("--no-resume", action="store_true", help="rerun cases already finished in --out")
    p.set_defaults(func=cmd_sweep)
    p = sub.add_parser("margins", help="largest push, payload, noise, stiffness error held, per terrain")
    p.add_argument("--terrains", nargs="+", default=list(SOFT_TERRAINS))
    p.add_argument("--kinds", nargs="+", default=["push", "push_back", "payload", "noise", "stiffness_low",
                                                  "stiffness_high"])
    p.add_argument("--iterations", type=int, default=5, help="bisection steps per search")
    p.add_argument("--duration", type=float, default=5.0)
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    p.add_argument("--out", default="results/margins")
    p.set_defaults(func=cmd_margins)
    p = sub.add_parser("stability", help="linearization, modes, closed-loop eigenvalues, sweeps")
    p.add_argument("--terrain", default="sand")
    p.add_argument("--json", default=None)
    p.add_argument("--plot", default=None, help="directory for the eigenvalue map and sweep curves")
    p.add_argument("--modes", type=int, default=8, help="open-loop modes to print")
    p.add_argument("--no-simulation", action="store_true",
                   help="skip the simulated sweeps and the full loop's linearization (~50 s)")
    p.set_defaults(func=cmd_stability)
    p = sub.add_parser("bench", help="speed and memory figures (prints them; asserts nothing)")
    p.add_argument("--json", default=None, help="write the figures as JSON here")
    p.add_argument("--duration", type=float, default=3.0, help="simulated seconds per real-time factor")
    p.add_argument("--terrains", nargs="+", default=None, help="default: the four soft terrains")
    p.add_argument("--sweep-cases", type=int, default=8, help="cases per sweep-throughput figure (0: skip)")
    p.add_argument("--soil-steps", type=int, default=3000, help="steps of the soil micro-benchmark")
    p.add_argument("--repeats", type=int, default=2, help="real-time factors: the fastest of this many runs")
    p.set_defaults(func=cmd_bench)
    sub.add_parser("demo", help="the main job on its built-in default: `reproduce` into results/").set_defaults(
        func=cmd_demo)
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ParameterError as e:
        sys.stderr.write(f"locosoil: error: {e}\n")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        sys.stderr.write("locosoil: interrupted\n")
        return 130


if __name__ == "__main__":
    sys.exit(main())
