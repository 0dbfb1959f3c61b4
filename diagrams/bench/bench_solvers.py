"""The walking loop as a first-class row of `locosoil bench` (trot, pace and walk on sand: real-time
factor, the leg MPC's solve times and deadline misses), and the solver comparison of the walking
leg MPC's QPs (`bench --solvers`).

The comparison captures every QP the walking leg MPC hands to its solver during a trot on sand
(the calls of `LinearMpc.SolveWith` that the unconstrained minimizer does not settle, their
arguments copied as they were), then solves each again with each solver, the reference being
OSQP through Drake's MathematicalProgram (the design card's path): solve time, iterations, and the
largest difference of the plan from the reference's, relative to the largest force.
"""

import contextlib
import copy
import time

import numpy as np

from locosoil.analysis.outcome.metrics import percentile
from locosoil.diagrams.scenario.schema import SOLVERS, Scenario

WALKING_ROWS = (("trot", 0.5), ("pace", 0.3), ("walk", 0.15))  # gait, m/s on sand (the walk matrix's)


def WalkingRows(duration: float = 3.0, repeats: int = 1) -> dict:
    """Per gait of WALKING_ROWS on sand for `duration` s: {"realtime_factor", "floor_realtime_factor",
    "over_floor", "leg_mpc_ms": {p50, p99, max}, "arm_mpc_ms", "deadline_misses", "fell"}. The two
    real-time factors are measured side by side (bench_side_by_side: the walking loop and the
    plant-only floor in turns of 0.2 s, the best ratio of `repeats` runs): the machine's speed
    drifts within a run (measured: a floor of 9.6x and 13.3x two minutes apart), and a row is
    judged against the floor of its own seconds. The solve times and misses are a RunWalk's (the
    walk JSON's)."""
    from locosoil.diagrams.bench.bench_side_by_side import FloorDiagram, SideBySide
    from locosoil.diagrams.builders.walking import MakeWalkingLoop, RunWalk, WalkPlan

    rows = {}
    for gait, speed in WALKING_ROWS:
        walk, _ = WalkPlan(gait, speed, duration=duration)
        scenario = Scenario(terrain="sand", duration=duration)
        pairs = [SideBySide([MakeWalkingLoop(scenario, walk)[0], FloorDiagram()], duration)
                 for _ in range(max(1, repeats))]
        rtf, floor = max(pairs, key=lambda p: p[0] / p[1])
        r = RunWalk(scenario, walk)[0]
        rows[gait] = {"speed": speed, "realtime_factor": rtf, "floor_realtime_factor": floor, "over_floor": rtf / floor,
                      "leg_mpc_ms": r.mpc_solve_ms["leg"], "arm_mpc_ms": r.mpc_solve_ms["arm"],
                      "deadline_misses": r.deadline_misses, "fell": r.fell}
    return rows


@contextlib.contextmanager
def CapturedQps(nu: int = 12):
    """While open, records (mpc, arguments, solution) of every SolveWith call of an MPC with `nu`
    inputs that went to the solver; yields the list."""
    from locosoil.systems.control import linear_mpc

    calls, original = [], linear_mpc.LinearMpc.SolveWith

    def recording(self, model, x0, r, u_prev, w=None, u_ref=None, plan=None, G_u=None, g_u=None, fail=False,
                  u_min=None, u_max=None, y_max=None):
        args = copy.deepcopy((model, x0, r, u_prev, w, u_ref, plan, G_u, g_u, fail, u_min, u_max, y_max))
        sol = original(self, *args)
        if self.nu == nu and sol.method not in ("unconstrained", None):
            calls.append((self, args, sol))
        return sol

    linear_mpc.LinearMpc.SolveWith = recording
    try:
        yield calls
    finally:
        linear_mpc.LinearMpc.SolveWith = original


def CompareSolvers(duration: float = 3.0, solvers=SOLVERS, repeats: int = 3) -> dict:
    """The walking leg MPC's QPs of a `duration` s trot on sand, solved again by each solver
    (fastest of `repeats` per QP): {"qps", "variables", "solvers": {name: {"solve_ms": {p50, p99,
    max}, "iterations_p50", "agreement": largest |plan - osqp's| / largest |force|}}}."""
    from locosoil.diagrams.builders.walking import RunWalk, WalkPlan

    walk, _ = WalkPlan("trot", 0.5, duration=duration)
    scenario = Scenario(terrain="sand", duration=duration)
    scenario.controller.leg.solver = "osqp"  # the reference path captures the QPs
    with CapturedQps() as calls:
        RunWalk(scenario, walk)
    from locosoil.systems.control.dense_qp import daqp_available

    solvers = ["osqp"] + [s for s in solvers if s != "osqp" and (s != "daqp" or daqp_available())]  # the reference first
    out = {"qps": len(calls), "variables": calls[0][0].Nc * calls[0][0].nu if calls else 0, "solvers": {}}
    reference = {}
    for name in solvers:
        times, iterations, plans, copies = [], [], [], {}
        for k, (mpc, args, _) in enumerate(calls):
            if id(mpc) not in copies:  # one copy (one scratch program) per MPC, as in the loop
                copies[id(mpc)] = mpc.WithSolver(name)
            m = copies[id(mpc)]
            best = np.inf
            for _ in range(max(1, repeats)):
                t0 = time.perf_counter()
                sol = m.SolveWith(*args)
                best = min(best, time.perf_counter() - t0)
            times.append(1e3 * best)
            iterations.append(sol.iterations)
            plans.append(sol.plan)
            if name == "osqp":
                reference[k] = sol.plan
        agreement = max((float(np.max(np.abs(p - reference[k])) / max(1.0, float(np.max(np.abs(reference[k])))))
                         for k, p in enumerate(plans) if k in reference), default=float("nan"))
        out["solvers"][name] = {"solve_ms": {"p50": percentile(times, 50), "p99": percentile(times, 99),
                                             "max": float(max(times)) if times else float("nan")},
                                "iterations_p50": percentile(iterations, 50), "agreement": agreement}
    return out


def FormatWalking(rows: dict, floor: float) -> list:
    """The walking rows, each against the floor measured beside it (`floor`, the run's first, where a
    row has none)."""
    lines = [f"walking on sand, side by side with the floor:{'':<1}{'RTF':>7}{'floor':>7}{'/floor':>8}"
             f"{'leg MPC p50/p99/max ms':>26}{'misses':>8}"]
    for gait, r in rows.items():
        leg, f = r["leg_mpc_ms"], r.get("floor_realtime_factor", floor)
        lines.append(f"  {gait} {r['speed']:g} m/s{'':<24}{r['realtime_factor']:>7.2f}{f:>7.2f}{r['realtime_factor'] / f:>8.3f}"
                     f"{leg['p50']:>10.3f} /{leg['p99']:>6.3f} /{leg['max']:>6.2f}{r['deadline_misses']['leg']:>8d}"
                     + ("  FELL" if r["fell"] else ""))
    return lines


def FormatSolvers(c: dict) -> list:
    lines = [f"solvers on the walking leg MPC's QPs ({c['qps']} QPs of a trot on sand, {c['variables']} variables; "
             "agreement: largest plan difference from OSQP's over the largest force)",
             f"  {'solver':<10}{'p50 ms':>9}{'p99 ms':>9}{'max ms':>9}{'iterations':>12}{'agreement':>12}"]
    for name, s in c["solvers"].items():
        ms = s["solve_ms"]
        lines.append(f"  {name:<10}{ms['p50']:>9.3f}{ms['p99']:>9.3f}{ms['max']:>9.3f}{s['iterations_p50']:>12.0f}"
                     f"{s['agreement']:>12.1e}")
    return lines
