"""The realistic robot's reports (`locosoil realism`): Table III under the realistic preset over
seeds, the error budget of its worst case (each realism factor alone), and the estimator's drift
per soil while standing and walking.

Every run is one task of a process pool; each finished task is written at once into
`realism.json` and `realism.md`, so an interrupted report keeps what it finished.
"""

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from locosoil.diagrams.scenario.realism import FACTORS, RealismPreset
from locosoil.models.soils.terrains import SOFT_TERRAINS

PARTS = ("table3", "budget", "drift")
DRIFT_WALK = {"gait": "trot", "speed": 0.5, "distance": 5.0}  # m/s, m
DRIFT_STAND = 5.0  # s standing (the reach of case 1)


def _reach(case_name, realism, only, seed):
    from locosoil.diagrams.builders.closed_loop import RunReach
    from locosoil.diagrams.experiments.table_iii import TableIIICases

    case = next(c for c in TableIIICases() if c.name == case_name)
    s = dataclasses.replace(case.scenario, realism=RealismPreset(realism, only), random_seed=int(seed))
    r, _ = RunReach(s)
    return {"error_abs": [float(e) for e in r.error_abs], "failure": r.failure}


def _drift(terrain, mode, seed):
    """The estimator against the truth: standing (the case-1 reach) or walking (DRIFT_WALK)."""
    from locosoil.analysis.outcome.walking_metrics import estimator_drift

    if mode == "stand":
        from locosoil.diagrams.builders.closed_loop import RunReach
        from locosoil.diagrams.scenario.schema import Scenario
        from locosoil.diagrams.experiments.table_iii import CaseOneTarget

        s = Scenario(terrain=terrain, target=CaseOneTarget(terrain), duration=DRIFT_STAND,
                     realism=RealismPreset("realistic"), random_seed=int(seed))
        r, reach = RunReach(s)
        logs, fell = {"state": reach.state, "estimated_state": reach.estimated_state}, r.failure is not None
    else:
        from locosoil.diagrams.scenario.schema import Scenario
        from locosoil.diagrams.builders.walking import RunWalk, WalkPlan

        walk, total = WalkPlan(DRIFT_WALK["gait"], DRIFT_WALK["speed"], distance=DRIFT_WALK["distance"])
        s = Scenario(terrain=terrain, duration=total, realism=RealismPreset("realistic"), random_seed=int(seed))
        r, logs = RunWalk(s, walk)
        fell = r.fell
    return {**estimator_drift(logs["state"], logs["estimated_state"]), "fell": bool(fell)}


def _task(t):
    try:
        out = _reach(*t[1:]) if t[0] == "reach" else _drift(*t[1:])
    except Exception as e:  # noqa: BLE001 (one run must not take the report down)
        out = {"error": f"{type(e).__name__}: {e}"}
    return {"task": list(t), **out}


def Tasks(parts=PARTS, seeds=range(10), budget_case: str = None) -> list:
    """("reach", case, preset, only_factor, seed) and ("drift", terrain, stand|walk, seed)."""
    from locosoil.diagrams.experiments.table_iii import TableIIICaseNames

    tasks = []
    if "table3" in parts:
        tasks += [("reach", c, "realistic", None, s) for c in TableIIICaseNames() for s in seeds]
    if "budget" in parts:
        case = budget_case or "compact_clay_1"
        tasks += [("reach", case, "ideal", f, s) for f in FACTORS for s in seeds]
    if "drift" in parts:
        tasks += [("drift", t, m, 0) for t in SOFT_TERRAINS for m in ("stand", "walk")]
    return tasks


def RunRealismReport(tasks, workers: int = 2, out_dir=None, stream=None) -> list:
    import sys

    from locosoil.diagrams.experiments.provenance import Provenance
    from locosoil.diagrams.experiments.reproduce import AtomicWrite, PoolResults

    stream = stream or sys.stderr
    rows = []
    for i, row in enumerate(PoolResults(_task, [(t,) for t in tasks], workers), start=1):
        rows.append({**row, **Provenance()})
        stream.write(f"[{i}/{len(tasks)}] {row['task']}\n")
        stream.flush()
        if out_dir is not None:
            out = Path(out_dir)
            AtomicWrite(out / "realism.json", json.dumps(rows, indent=2))
            AtomicWrite(out / "realism.md", RealismMarkdown(rows))
    return rows


def _reach_rows(rows, preset, only):
    by = {}
    for r in rows:
        t = r["task"]
        if t[0] == "reach" and t[2] == preset and t[3] == only:
            by.setdefault(t[1], []).append(r)
    return by


def RealismMarkdown(rows) -> str:
    """Table III under the realistic preset (mean and worst per axis over the seeds, the paper's
    beside), the error budget, the drift table."""
    from locosoil.models.soils.terrains import PaperTableIII

    paper = {f"{c.terrain}_{c.case}": c for c in PaperTableIII()}
    out = ["# The realistic robot", ""]
    table = _reach_rows(rows, "realistic", None)
    if table:
        out += ["## Table III under `realism: realistic` (mm per axis; mean and worst over the seeds)", "",
                "| case | seeds | failed | mean x / y / z | worst x / y / z | worst axis | paper x / y / z |",
                "|---|---|---|---|---|---|---|"]
        worst_all = 0.0
        for case, rs in table.items():
            e = np.array([r["error_abs"] for r in rs if "error_abs" in r]) * 1e3
            failed = sum(1 for r in rs if r.get("failure") or r.get("error"))
            p = paper[case]
            pe = " / ".join(f"{1e3 * v:.1f}" for v in p.error)
            if len(e) == 0:
                out.append(f"| {case} | {len(rs)} | {failed} | - | - | - | {pe} |")
                continue
            worst_all = max(worst_all, float(e.max()))
            out.append(f"| {case} | {len(rs)} | {failed} | " + " / ".join(f"{v:.3f}" for v in e.mean(axis=0)) + " | "
                       + " / ".join(f"{v:.3f}" for v in e.max(axis=0)) + f" | {e.max():.3f} | {pe} |")
        out += ["", f"Worst per-axis error over every case and seed: {worst_all:.3f} mm (target 5 mm, goal 1 mm).", ""]
    budget = {f: _reach_rows(rows, "ideal", f) for f in FACTORS}
    if any(budget.values()):
        out += ["## Error budget: the case with each realism factor alone (mm, worst axis over the seeds)", "",
                "| factor | case | seeds | mean of the worst axis | worst |", "|---|---|---|---|---|"]
        for f, by in budget.items():
            for case, rs in by.items():
                e = np.array([max(r["error_abs"]) for r in rs if "error_abs" in r]) * 1e3
                if len(e):
                    out.append(f"| {f} | {case} | {len(e)} | {e.mean():.3f} | {e.max():.3f} |")
        out.append("")
    drift = [r for r in rows if r["task"][0] == "drift"]
    if drift:
        out += ["## Estimator drift (realistic preset)", "",
                "| soil | mode | distance (m) | position drift (mm) | % of distance | height drift (mm) | yaw drift (deg) | "
                "yaw drift (deg/m) | fell |", "|---|---|---|---|---|---|---|---|---|"]
        for r in sorted(drift, key=lambda r: (r["task"][1], r["task"][2])):
            if "error" in r:
                out.append(f"| {r['task'][1]} | {r['task'][2]} | ERROR {r['error']} | | | | | | |")
                continue
            pc = "-" if r["drift_percent"] is None else f"{r['drift_percent']:.2f}"
            ypm = "-" if r["yaw_drift_deg_per_m"] is None else f"{r['yaw_drift_deg_per_m']:+.3f}"
            out.append(f"| {r['task'][1]} | {r['task'][2]} | {r['distance']:.2f} | {1e3 * r['position_drift']:.1f} | {pc} | "
                       f"{1e3 * r['height_drift']:+.1f} | {r['yaw_drift_deg']:+.3f} | {ypm} | {'yes' if r['fell'] else 'no'} |")
        out.append("")
    return "\n".join(out) + "\n"
