"""Disturbance margins: the largest push, payload, state noise and model-stiffness error the one
controller configuration holds, per terrain, found by bisection.

Kind "push" is push recovery by stepping (diagrams.builders.push_recovery): the standing robot, gripper
held in the trunk frame, pushed at 1 s in each of the 8 horizontal directions (0, 45, ... 315 deg;
0 = forward), one search per direction; "held": no fall, tilt <= 10 deg, standing still again by
the end (3.5 s after the push). The other kinds run the paper's case-1 target of the terrain with
the stance controller alone for `duration` s; "held" there means the run did not fall or diverge
and the end-effector error is back under 5 mm per axis (mean over the last 0.5 s). Their pushes
act at 2.5 s, spread over 10 ms, sideways (+y, the narrower side of the stance: 0.6 m against
0.8 m; kind "push_stance") or backwards (-x, against the reaching arm; kind "push_stance_back",
the weakest direction in the random-direction sweeps). The stiffness search gives the
controller's model the ground's own soil with K_N and K_H scaled by (1 + error), below and above
0. (The paper's mismatch, a model built for sand on every ground, is the default of every case:
Table III.)

Each (terrain, disturbance[, direction]) search is one task; tasks run in a process pool.
"""

import json
from pathlib import Path
from typing import Optional

from locosoil.diagrams.scenario.schema import ControllerModel, Push, Scenario, StateNoise
from locosoil.diagrams.experiments.table_iii import CaseOneTarget
from locosoil.models.soils.terrains import SOFT_TERRAINS

HELD_ERROR = 5e-3  # m per axis
# disturbance -> (unit, the range searched [held end, failing end])
SEARCHES = {
    "push": ("N s", (0.0, 200.0)),  # stepping, 8 directions
    "push_stance": ("N s", (0.0, 200.0)),  # standing alone, reaching, sideways, +y
    "push_stance_back": ("N s", (0.0, 200.0)),  # standing alone, reaching, backwards, -x
    "payload": ("kg", (0.0, 20.0)),
    "noise": ("sigma (m, rad; m/s, rad/s)", (0.0, 0.05)),
    "stiffness_low": ("fraction", (0.0, -0.9)),
    "stiffness_high": ("fraction", (0.0, 10.0)),
}


def DisturbedScenario(terrain: str, kind: str, value: float, duration: float = 5.0) -> Scenario:
    """The case-1 target of `terrain` with one disturbance set to `value`."""
    s = Scenario(terrain=terrain, target=CaseOneTarget(terrain), duration=duration)
    if kind in ("push_stance", "push_stance_back"):
        direction = [0.0, 1.0, 0.0] if kind == "push_stance" else [-1.0, 0.0, 0.0]
        s.push = Push(impulse=value, direction=direction, time=2.5, duration=0.01)
    elif kind == "payload":
        s.payload = value
    elif kind == "noise":
        s.state_noise = StateNoise(position=value, velocity=value)
    elif kind in ("stiffness_low", "stiffness_high"):
        s.controller_model = ControllerModel(terrain=terrain, stiffness_error=value)
    else:
        raise ValueError(f"unknown disturbance {kind!r}")
    return s


def Held(result) -> bool:
    return result.failure is None and max(result.error_abs) <= HELD_ERROR


def _run(terrain, kind, value, duration, direction_deg=None):
    if kind == "push":
        from locosoil.diagrams.builders.push_recovery import PushRecoveryRun

        r, _ = PushRecoveryRun(terrain, value, direction_deg)
        return {"value": value, "held": r.held, "failure": r.failure, "tilt_max_deg": r.trunk_tilt_max_deg,
                "steps": r.steps, "rest_time": r.rest_time, "displacement": r.displacement}
    from locosoil.diagrams.builders.closed_loop import RunReach

    r, _ = RunReach(DisturbedScenario(terrain, kind, value, duration))
    return {"value": value, "held": Held(r), "error_max": max(r.error_abs), "failure": r.failure,
            "tilt_max_deg": r.trunk_tilt_max_deg}


def SearchMargin(terrain: str, kind: str, iterations: int = 5, duration: float = 5.0,
                 direction_deg: float = None) -> dict:
    """Bisection between the held end (0: no disturbance) and the failing end of SEARCHES[kind]
    (kind "push": along `direction_deg`). Returns the largest value held, the smallest that
    failed (None when the whole range held) and every run."""
    unit, (lo, hi) = SEARCHES[kind]
    head = {"terrain": terrain, "kind": kind, "direction_deg": direction_deg, "unit": unit}
    runs = [_run(terrain, kind, hi, duration, direction_deg)]
    if runs[0]["held"]:
        return {**head, "held": hi, "failed": None, "runs": runs, "note": "the whole range held"}
    base = _run(terrain, kind, lo, duration, direction_deg)
    runs.append(base)
    if not base["held"]:
        return {**head, "held": None, "failed": lo, "runs": runs, "note": "the undisturbed case failed"}
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        r = _run(terrain, kind, mid, duration, direction_deg)
        runs.append(r)
        if r["held"]:
            lo = mid
        else:
            hi = mid
    return {**head, "held": lo, "failed": hi, "runs": runs, "note": ""}


def MarginTasks(terrains, kinds) -> list:
    """(terrain, kind, direction_deg or None) per search: kind "push" once per direction."""
    from locosoil.diagrams.builders.push_recovery import DIRECTIONS_DEG

    return [(t, k, d) for t in terrains for k in kinds for d in (DIRECTIONS_DEG if k == "push" else (None,))]


def RunMargins(terrains=SOFT_TERRAINS, kinds=tuple(SEARCHES), iterations: int = 5, duration: float = 5.0,
               workers: int = 2, out_dir: Optional[str] = None, stream=None) -> list:
    """All searches, `workers` at a time; writes margins.json and margins.md into out_dir."""
    import sys

    from locosoil.diagrams.experiments.provenance import Provenance
    from locosoil.diagrams.experiments.reproduce import PoolResults

    stream = stream or sys.stderr
    tasks = MarginTasks(terrains, kinds)
    results = []
    for i, r in enumerate(PoolResults(SearchMargin, [(t, k, iterations, duration, d) for t, k, d in tasks], workers),
                          start=1):
        r = {**r, **Provenance()}
        results.append(r)
        where = "" if r["direction_deg"] is None else f" {r['direction_deg']:g} deg"
        stream.write(f"[{i}/{len(tasks)}] {r['terrain']:<13} {r['kind'] + where:<17} held {r['held']} "
                     f"failed {r['failed']} {r['note']}\n")
        stream.flush()
        if out_dir is not None:  # what is finished is kept, should the run be interrupted
            _Write(Path(out_dir), results)
    order = {tkd: i for i, tkd in enumerate(tasks)}
    results.sort(key=lambda r: order[(r["terrain"], r["kind"], r["direction_deg"])])
    if out_dir is not None:
        _Write(Path(out_dir), results)
    return results


def _Write(out: Path, results) -> None:
    from locosoil.diagrams.experiments.reproduce import AtomicWrite

    text = "# Disturbance margins\n\n" + MarginsTable(results) + "\n"
    if any(r["kind"] == "push" for r in results):
        text += "\n## Push recovery by stepping: the largest impulse held (N s) per direction\n\n" + PushTable(results) + "\n"
    AtomicWrite(out / "margins.json", json.dumps(results, indent=2))
    AtomicWrite(out / "margins.md", text)


def _Cell(r) -> str:
    if r is None:
        return "-"
    if r["failed"] is None:
        return f"all held, to {r['held']:g}"
    if r["held"] is None:
        return "none"
    return f"{r['held']:.4g} (fails at {r['failed']:.4g})"


def PushTable(results) -> str:
    """Markdown: per terrain, the largest stepping push held per direction, and the least of them."""
    push = [r for r in results if r["kind"] == "push"]
    dirs = sorted(dict.fromkeys(r["direction_deg"] for r in push))
    terrains = list(dict.fromkeys(r["terrain"] for r in push))
    by = {(r["terrain"], r["direction_deg"]): r for r in push}
    lines = ["| terrain | " + " | ".join(f"{d:g} deg" for d in dirs) + " | least held |", "|" + "---|" * (len(dirs) + 2)]
    for t in terrains:
        held = [by[(t, d)]["held"] for d in dirs if (t, d) in by and by[(t, d)]["held"] is not None]
        least = f"{min(held):.4g}" if len(held) == len(dirs) else "none"
        lines.append(f"| {t} | " + " | ".join(_Cell(by.get((t, d))) for d in dirs) + f" | {least} |")
    return "\n".join(lines)


def MarginsTable(results) -> str:
    """Markdown: per terrain, the largest value held (and the smallest failing) per disturbance;
    for the stepping push, the least over its directions (PushTable has them all)."""
    kinds = list(dict.fromkeys(r["kind"] for r in results))
    terrains = list(dict.fromkeys(r["terrain"] for r in results))
    by = {}
    for r in results:  # the stepping push: its weakest direction
        key = (r["terrain"], r["kind"])
        if key not in by or (r["held"] or 0.0) < (by[key]["held"] or 0.0):
            by[key] = r
    head = "| terrain | " + " | ".join(f"{k} ({SEARCHES[k][0]})" for k in kinds) + " |"
    lines = [head, "|" + "---|" * (len(kinds) + 1)]
    for t in terrains:
        lines.append(f"| {t} | " + " | ".join(_Cell(by.get((t, k))) for k in kinds) + " |")
    return "\n".join(lines)
