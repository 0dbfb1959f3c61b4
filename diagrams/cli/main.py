"""The `locosoil` command line. A thin layer: it parses the flags and calls
`locosoil.diagrams.cli.commands`, which builds a Scenario and calls the diagrams.

Subcommands: `terrains` (Table I), `stand` (the PD standing baseline), `reach` (one arm-reach case
with the whole-body MPC), `walk` (a gait on the soil), `fetch` (walk to a stance, reach a world
target), `push` (push recovery by stepping), `reproduce` (the paper's Table III and the
loco-manipulation suite, in parallel), `sweep` (Monte Carlo, resumable, process pool or Dask),
`margins` (disturbance limits), `stability` (linearization and modes), `bench` (speed and memory
figures), `demo` (the main job on its built-in default: `reproduce --suite all` into results/). Bad input prints one
line naming the field and its allowed range, and exits with code 2.
"""

from __future__ import annotations

import argparse
import os
import sys

# Before numpy loads: one BLAS thread. locosoil's matrices are small and BLAS threads only
# contend with the sweep's worker processes (README, "Hot path"); a value the user set wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from locosoil.diagrams.cli import commands as C  # noqa: E402
from locosoil.diagrams.cli import commands_loco as L  # noqa: E402
from locosoil.diagrams.cli import commands_catalogues as K  # noqa: E402
from locosoil.models.errors import ParameterError  # noqa: E402
from locosoil.models.soils.terrains import SOFT_TERRAINS, TERRAIN_NAMES  # noqa: E402

EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, no usage dump
        sys.stderr.write(f"locosoil: error: {message}\n")
        raise SystemExit(EXIT_BAD_INPUT)


def _scenario_args(p: argparse.ArgumentParser, duration: float):
    """The flags that set Scenario fields; each overrides the scenario only when passed."""
    p.add_argument("--robot", default=None, metavar="NAME|FILE.yaml",
                   help="a built-in robot (locosoil robots) or a robot spec file (scenario: robot; default paper; "
                        "stand, reach and walk build another robot so far)")
    p.add_argument("--terrain", default=None,
                   help=f"one of {', '.join(TERRAIN_NAMES)}, or a YAML file of soil fields (scenario: terrain)")
    p.add_argument("--duration", type=float, default=None,
                   help=f"simulated seconds (scenario: duration; default {duration:g} s)")
    p.add_argument("--time-step", type=float, default=None, help="plant step (s; scenario: time_step; default 0.5 ms)")
    p.add_argument("--soil-scheme", default=None, choices=("implicit", "explicit"),
                   help="the soil force's time stepping (scenario: soil_scheme; default implicit)")
    p.add_argument("--scenario-file", default=None, help="YAML file of named scenarios")
    p.add_argument("--scenario-name", default=None, help="which scenario of --scenario-file")
    p.add_argument("--scenario-text", default="{}", help='inline YAML overrides, e.g. "{soil: {n: 1.2}}"')
    p.add_argument("--json", default=None, help="write the outcome as JSON here")
    p.add_argument("--ground", default=None, metavar="FILE.yaml",
                   help="the ground: a height map and soil patches (scenario: ground; default flat, one soil)")
    p.add_argument("--meshcat", action="store_true",
                   help="live Meshcat view: prints its URL and paces the run (scenario: visualize)")
    p.add_argument("--realtime-rate", type=float, default=None,
                   help="target real-time rate of the live view (scenario: realtime_rate; default 1.0; 0: as fast as it goes)")
    _realism_args(p)


def _target_rpy_arg(p: argparse.ArgumentParser, where: str):
    p.add_argument("--target-rpy", type=float, nargs=3, default=None, metavar=("R", "P", "Y"),
                   help=f"the gripper's orientation {where}: roll, pitch, yaw (deg, world; Drake's RollPitchYaw; "
                        "scenario: target_rpy); default: its position alone")


def _adapt_arg(p: argparse.ArgumentParser):
    p.add_argument("--adapt", default=None, choices=("on", "off"),
                   help="on (default): the leg MPC takes the soil each foot learns; off: its fixed model "
                        "(scenario: controller.adapt)")


def _realism_args(p: argparse.ArgumentParser, seed: bool = True):
    p.add_argument("--realism", default=None,
                   help="ideal (default: exact state, model = plant) or realistic (sensors, estimator, actuators, "
                        "model error, camera; scenario: realism.preset)")
    if seed:
        p.add_argument("--seed", type=int, default=None,
                       help="seed of the run's random draws: sensor noise, model error (scenario: random_seed)")


def BuildParser() -> argparse.ArgumentParser:
    """The `locosoil` argument parser (every flag has help text; tests/test_cli.py checks it)."""
    parser = _Parser(prog="locosoil", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    p = sub.add_parser("terrains", help="print both soil catalogues (Table I and the Bekker soils)")
    p.add_argument("--json", default=None, help="write every entry's parameters (SI) as JSON here ('-': stdout)")
    p.set_defaults(func=K.cmd_terrains)
    p = sub.add_parser("robots", help="list the robot specs: mass, DoF, standing height, arm reach, source, license")
    p.add_argument("--robot", nargs="+", default=None, metavar="NAME|FILE.yaml",
                   help="these specs only (a built-in name or a spec file; default: every built-in robot)")
    p.add_argument("--json", default=None, help="write each robot's figures as JSON here ('-': stdout)")
    p.set_defaults(func=K.cmd_robots)
    p = sub.add_parser("stand", help="PD standing baseline")
    _scenario_args(p, duration=C.STAND_DURATION)
    p.set_defaults(func=C.cmd_stand)
    p = sub.add_parser("reach", help="one arm-reach case with the whole-body MPC")
    _scenario_args(p, duration=C.REACH_DURATION)
    p.add_argument("--target", type=float, nargs=3, default=None, metavar=("X", "Y", "Z"),
                   help="end-effector target (m, world); default the paper's sand target 1")
    _target_rpy_arg(p, "at the target")
    p.add_argument("--html", default=None, help="write a self-contained Meshcat replay here")
    p.set_defaults(func=C.cmd_reach)
    p = sub.add_parser("walk", help="walk on the soil: start standing, accelerate, walk, stop, settle")
    for flag, kw in (("--terrain", dict(default=None, help=f"one of {', '.join(TERRAIN_NAMES)}, or a YAML file")),
                     ("--robot", dict(default=None, metavar="NAME|FILE.yaml", help="a built-in robot (locosoil robots) "
                                      "or a robot spec file (scenario: robot; default paper)")),
                     ("--gait", dict(default="trot", help="trot (default), pace or walk")),
                     ("--speed", dict(type=float, default=0.5, help="forward speed (m/s; default 0.5)")),
                     ("--lateral", dict(type=float, default=0.0, help="lateral speed, left positive (m/s)")),
                     ("--yaw-rate", dict(type=float, default=0.0, help="turning rate (rad/s)")),
                     ("--distance", dict(type=float, default=None, help="walk this far (m), then stop and settle")),
                     ("--duration", dict(type=float, default=None, help="or simulate this long (s)")),
                     ("--time-step", dict(type=float, default=None, help="plant step (s; default 0.5 ms)")),
                     ("--scenario-file", dict(default=None, help="YAML file of named scenarios")),
                     ("--scenario-name", dict(default=None, help="which scenario of --scenario-file")),
                     ("--scenario-text", dict(default="{}", help="inline YAML overrides of scenario fields")),
                     ("--ground", dict(default=None, metavar="FILE.yaml", help="the ground: a height map and soil "
                                                                                 "patches (scenario: ground)")),
                     ("--course", dict(default=None, metavar="NAME", help="a named course (diagrams/scenarios/"
                                       "courses.yaml: sand_slope, clay_steps, rough_gravel, transition): its "
                                       "ground, gait and route, in place of --distance, --duration and --ground")),
                     ("--json", dict(default=None, help="write the outcome as JSON here")),
                     ("--plot", dict(default=None, help="directory for the walk's figures (path, speed, gait, feet; "
                                                        "the soil learnt against the truth)")),
                     ("--logs", dict(default=None, metavar="FILE.npz", help="write the walk's logs (state, "
                                     "contact, the soil's contact state, the soil estimate) here")),
                     ("--payload", dict(type=float, default=None, help="an unknown payload at the gripper (kg; "
                                                                        "scenario: payload)")),
                     ("--hold-ee", dict(default="trunk", help="hold the gripper in the trunk frame (carry, default) "
                                                              "or in world (it should not move while the base walks)")),
                     ("--html", dict(default=None, help="write a self-contained Meshcat replay here"))):
        p.add_argument(flag, **kw)
    _target_rpy_arg(p, "held while walking (with --hold-ee: in world, or in the trunk frame as it starts)")
    _realism_args(p)
    _adapt_arg(p)
    p.set_defaults(func=C.cmd_walk, soil_scheme=None, meshcat=False, realtime_rate=None)
    p = sub.add_parser("fetch", help="walk to a stance from which a world target is in reach, stop, reach it")
    _scenario_args(p, duration=0.0)
    p.add_argument("--target", type=float, nargs=3, required=True, metavar=("X", "Y", "Z"),
                   help="the target (m, world): up to 5 m from the robot, any bearing, heights the stance reaches")
    _target_rpy_arg(p, "at the target")
    p.add_argument("--plot", default=None, help="directory for the fetch's figure (path, end-effector error)")
    p.add_argument("--html", default=None, help="write a self-contained Meshcat replay here")
    _adapt_arg(p)
    p.set_defaults(func=L.cmd_fetch)
    p = sub.add_parser("push", help="push the standing robot (scenario: push); it steps when standing cannot hold it")
    _scenario_args(p, duration=1.0 + 3.5)
    p.add_argument("--impulse", type=float, default=None, help="the push (N s; scenario: push.impulse; default 50)")
    p.add_argument("--direction", type=float, default=None,
                   help="its horizontal direction (deg, 0 = forward, 90 = left; default 180, backwards)")
    p.add_argument("--stand-only", action="store_true", help="no steps: the stance controller alone, to compare")
    _adapt_arg(p)
    p.set_defaults(func=L.cmd_push)
    p = sub.add_parser("walk-matrix", help="the walking benchmark: every gait on every soft soil, turning, "
                                           "side-stepping, 1 m/s, a 10x softer soil; figures against the targets")
    p.add_argument("--cases", nargs="+", default=None, help="a subset of the case names (default: all)")
    p.add_argument("--courses", action="store_true",
                   help="the named courses (diagrams/scenarios/courses.yaml) instead of the flat-ground cases")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="parallel processes (default: one per core)")
    p.add_argument("--out", default="results/walking", help="output directory (default results/walking)")
    p.add_argument("--realism", default="ideal", help="the robot: ideal (default) or realistic (seed 0)")
    _adapt_arg(p)
    p.set_defaults(func=L.cmd_walk_matrix)
    p = sub.add_parser("soil-estimation", help="the soil each foot learns against the truth, its re-convergence "
                                               "on a change of soil, the walk matrix learnt vs fixed")
    p.add_argument("--parts", nargs="+", default=["soils", "change"],
                   help="soils, change, adapt (default: soils change; adapt runs the walk matrix twice)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="parallel processes (default: one per core)")
    p.add_argument("--out", default="results/soil_estimation", help="output directory (default results/soil_estimation)")
    p.set_defaults(func=L.cmd_soil_estimation)
    p = sub.add_parser("realism", help="the realistic robot's reports: Table III over seeds, the error budget, "
                                       "the estimator's drift")
    p.add_argument("--parts", nargs="+", default=["table3", "budget", "drift"], help="table3, budget, drift (default: all)")
    p.add_argument("--seeds", type=int, default=10, help="seeds per case (default 10)")
    p.add_argument("--budget-case", default="compact_clay_1", help="the Table III case of the error budget")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="parallel processes (default: one per core)")
    p.add_argument("--out", default="results/realism", help="output directory (default results/realism)")
    p.set_defaults(func=L.cmd_realism)
    p = sub.add_parser("reproduce", help="the paper's Table III (and random targets) and the loco-manipulation suite")
    p.add_argument("--suite", default="table3", choices=("table3", "loco", "all"),
                   help="table3 (default): the paper's Table III; loco: fetch, hold and carry per soft soil; all: both")
    p.add_argument("--out", default="results", help="output directory (default results/)")
    p.add_argument("--random-targets", type=int, default=0, help="random targets per terrain, beyond the paper's 3")
    p.add_argument("--seed", type=int, default=0, help="seed of the random targets and of the realism's draws")
    _realism_args(p, seed=False)
    p.add_argument("--workers", type=int, default=None, help="parallel processes (default: one per core)")
    p.add_argument("--duration", type=float, default=None, help="simulated seconds per case (default 5)")
    p.add_argument("--cases", nargs="+", default=None, help="run only these cases (e.g. sand_1 gravel_2)")
    p.add_argument("--no-replay", action="store_true", help="skip the Meshcat HTML replays")
    p.add_argument("--no-resume", action="store_true", help="rerun cases already finished in --out")
    p.add_argument("--robot", default=None, metavar="NAME|FILE.yaml",
                   help="another robot's Table-III-style suite (its twelve targets in its arm's workspace; "
                        "diagrams/scenarios/table_III_<robot>.yaml) and loco suite, scaled to it; default paper")
    p.set_defaults(func=C.cmd_reproduce)
    p = sub.add_parser("sweep", help="Monte Carlo: random targets x terrains x disturbances, resumable")
    p.add_argument("--terrains", nargs="+", default=list(SOFT_TERRAINS), help="default: the four soft terrains")
    p.add_argument("--random-targets", type=int, default=10, help="random targets per terrain")
    p.add_argument("--seed", type=int, default=0, help="seed of the random targets, push directions and realism draws")
    _realism_args(p, seed=False)
    p.add_argument("--push", type=float, nargs="+", default=None, metavar="N_S",
                   help="push impulses (N s) at 2.5 s, random horizontal direction per target")
    p.add_argument("--payload", type=float, nargs="+", default=None, metavar="KG", help="unknown payloads (kg)")
    p.add_argument("--noise", type=float, nargs="+", default=None, metavar="SIGMA",
                   help="state-noise sigmas (m, rad; m/s, rad/s)")
    p.add_argument("--duration", type=float, default=5.0, help="simulated seconds per case")
    p.add_argument("--out", default="results/sweep", help="output directory (default results/sweep; resumable)")
    p.add_argument("--executor", default="process", help="process (default) or dask")
    p.add_argument("--scheduler", default=None, help="a Dask scheduler address (default: a LocalCluster)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="parallel processes (default: one per core)")
    p.add_argument("--figures", action="store_true", help="also write each case's figures")
    p.add_argument("--no-resume", action="store_true", help="rerun cases already finished in --out")
    p.set_defaults(func=C.cmd_sweep)
    p = sub.add_parser("margins", help="largest push, payload, noise, stiffness error held, per terrain")
    p.add_argument("--terrains", nargs="+", default=list(SOFT_TERRAINS), help="default: the four soft terrains")
    p.add_argument("--kinds", nargs="+", default=["push", "push_stance", "push_stance_back", "payload", "noise",
                                                  "stiffness_low", "stiffness_high"],
                   help="searches: push (recovery by stepping, 8 directions), push_stance, push_stance_back "
                        "(standing alone, +y and -x), payload, noise, stiffness_low, stiffness_high (default: all)")
    p.add_argument("--iterations", type=int, default=5, help="bisection steps per search")
    p.add_argument("--duration", type=float, default=5.0,
                   help="simulated seconds per trial run of the reach searches (push: always 3.5 s after the push)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="parallel processes (default: one per core)")
    p.add_argument("--out", default="results/margins", help="output directory (default results/margins)")
    p.set_defaults(func=C.cmd_margins)
    p = sub.add_parser("stability", help="linearization, modes, closed-loop eigenvalues, sweeps")
    p.add_argument("--terrain", default="sand", help=f"one of {', '.join(TERRAIN_NAMES)} (default sand)")
    p.add_argument("--json", default=None, help="write the full result as JSON here")
    p.add_argument("--plot", default=None, help="directory for the eigenvalue map and sweep curves")
    p.add_argument("--modes", type=int, default=8, help="open-loop modes to print")
    p.add_argument("--no-simulation", action="store_true",
                   help="skip the simulated sweeps and the full loop's linearization (~50 s)")
    p.set_defaults(func=C.cmd_stability)
    p = sub.add_parser("bench", help="speed and memory figures (prints them; asserts nothing)")
    p.add_argument("--json", default=None, help="write the figures as JSON here")
    p.add_argument("--duration", type=float, default=3.0, help="simulated seconds per real-time factor")
    p.add_argument("--terrains", nargs="+", default=None, help="default: the four soft terrains")
    p.add_argument("--sweep-cases", type=int, default=8, help="cases per sweep-throughput figure (0: skip)")
    p.add_argument("--soil-steps", type=int, default=3000, help="steps of the soil micro-benchmark")
    p.add_argument("--repeats", type=int, default=2, help="real-time factors: the fastest of this many runs")
    p.add_argument("--robot", nargs="+", default=None, metavar="NAME|FILE.yaml",
                   help="also the standing loop's real-time factor on sand of these robots, beside the paper's")
    p.add_argument("--profile", action="store_true",
                   help="also print where one closed-loop second goes (wall time per Python entry point, C++ rest)")
    p.add_argument("--solvers", action="store_true",
                   help="also solve the walking leg MPC's QPs of a trot again with each solver (daqp, osqp, clarabel)")
    p.set_defaults(func=C.cmd_bench)
    sub.add_parser("demo", help="the main job on its built-in default: `reproduce` into results/").set_defaults(
        func=C.cmd_demo)
    return parser


def main(argv=None) -> int:
    args = BuildParser().parse_args(argv)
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
