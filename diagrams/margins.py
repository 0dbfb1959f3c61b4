"""Disturbance margins: the largest push, payload, state noise and model-stiffness error the one
controller configuration holds, per terrain, found by bisection.

"Held" means the run did not fall or diverge and the end-effector error is back under 5 mm per
axis (mean over the last 0.5 s). Every search runs the paper's case-1 target of the terrain for
`duration` s; a push acts at 2.5 s, spread over 10 ms, sideways (+y, the narrower side of the
stance: 0.6 m against 0.8 m; kind "push") or backwards (-x, against the reaching arm; kind
"push_back", the weakest direction in the random-direction sweeps). The stiffness search gives the controller's model the ground's own
soil with K_N and K_H scaled by (1 + error), below and above 0. (The paper's mismatch, a model
built for sand on every ground, is the default of every case: Table III.)

Each (terrain, disturbance) search is one task; tasks run in a process pool.
"""

import concurrent.futures
import json
import multiprocessing
from pathlib import Path
from typing import Optional

from locosoil.diagrams.scenario import ControllerModel, Push, Scenario, StateNoise
from locosoil.diagrams.table_iii import CaseOneTarget
from locosoil.models.terrains import SOFT_TERRAINS

HELD_ERROR = 5e-3  # m per axis
# disturbance -> (unit, the range searched [held end, failing end])
SEARCHES = {
    "push": ("N s", (0.0, 200.0)),  # sideways, +y
    "push_back": ("N s", (0.0, 200.0)),  # backwards, -x
    "payload": ("kg", (0.0, 20.0)),
    "noise": ("sigma (m, rad; m/s, rad/s)", (0.0, 0.05)),
    "stiffness_low": ("fraction", (0.0, -0.9)),
    "stiffness_high": ("fraction", (0.0, 10.0)),
}


def DisturbedScenario(terrain: str, kind: str, value: float, duration: float = 5.0) -> Scenario:
    """The case-1 target of `terrain` with one disturbance set to `value`."""
    s = Scenario(terrain=terrain, target=CaseOneTarget(terrain), duration=duration)
    if kind in ("push", "push_back"):
        direction = [0.0, 1.0, 0.0] if kind == "push" else [-1.0, 0.0, 0.0]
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


def _run(terrain, kind, value, duration):
    from locosoil.diagrams.closed_loop import RunReach

    r, _ = RunReach(DisturbedScenario(terrain, kind, value, duration))
    return {"value": value, "held": Held(r), "error_max": max(r.error_abs), "failure": r.failure,
            "tilt_max_deg": r.trunk_tilt_max_deg}


def SearchMargin(terrain: str, kind: str, iterations: int = 5, duration: float = 5.0) -> dict:
    """Bisection between the held end (0: no disturbance) and the failing end of SEARCHES[kind].
    Returns the largest value held, the smallest that failed (None when the whole range held)
    and every run."""
    unit, (lo, hi) = SEARCHES[kind]
    runs = [_run(terrain, kind, hi, duration)]
    if runs[0]["held"]:
        return {"terrain": terrain, "kind": kind, "unit": unit, "held": hi, "failed": None, "runs": runs,
                "note": "the whole range held"}
    base = _run(terrain, kind, lo, duration)
    runs.append(base)
    if not base["held"]:
        return {"terrain": terrain, "kind": kind, "unit": unit, "held": None, "failed": lo, "runs": runs,
                "note": "the undisturbed case failed"}
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        r = _run(terrain, kind, mid, duration)
        runs.append(r)
        if r["held"]:
            lo = mid
        else:
            hi = mid
    return {"terrain": terrain, "kind": kind, "unit": unit, "held": lo, "failed": hi, "runs": runs, "note": ""}


def RunMargins(terrains=SOFT_TERRAINS, kinds=tuple(SEARCHES), iterations: int = 5, duration: float = 5.0,
               workers: int = 2, out_dir: Optional[str] = None, stream=None) -> list:
    """All searches, `workers` at a time; writes margins.json and margins.md into out_dir."""
    import sys

    from locosoil.diagrams.reproduce import AtomicWrite, SingleThreadedChildren

    stream = stream or sys.stderr
    tasks = [(t, k) for t in terrains for k in kinds]
    results = []
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=max(1, workers), mp_context=ctx) as pool:
        with SingleThreadedChildren():
            futures = {pool.submit(SearchMargin, t, k, iterations, duration): (t, k) for t, k in tasks}
        for i, f in enumerate(concurrent.futures.as_completed(futures), start=1):
            r = f.result()
            results.append(r)
            stream.write(f"[{i}/{len(tasks)}] {r['terrain']:<13} {r['kind']:<15} held {r['held']} "
                         f"failed {r['failed']} {r['note']}\n")
            stream.flush()
    order = {tk: i for i, tk in enumerate(tasks)}
    results.sort(key=lambda r: order[(r["terrain"], r["kind"])])
    if out_dir is not None:
        out = Path(out_dir)
        AtomicWrite(out / "margins.json", json.dumps(results, indent=2))
        AtomicWrite(out / "margins.md", "# Disturbance margins\n\n" + MarginsTable(results) + "\n")
    return results


def MarginsTable(results) -> str:
    """Markdown: per terrain, the largest value held (and the smallest failing) per disturbance."""
    kinds = list(dict.fromkeys(r["kind"] for r in results))
    terrains = list(dict.fromkeys(r["terrain"] for r in results))
    by = {(r["terrain"], r["kind"]): r for r in results}
    head = "| terrain | " + " | ".join(f"{k} ({SEARCHES[k][0]})" for k in kinds) + " |"
    lines = [head, "|" + "---|" * (len(kinds) + 1)]
    for t in terrains:
        cells = []
        for k in kinds:
            r = by.get((t, k))
            if r is None:
                cells.append("-")
            elif r["failed"] is None:
                cells.append(f"all held, to {r['held']:g}")
            elif r["held"] is None:
                cells.append("none")
            else:
                cells.append(f"{r['held']:.4g} (fails at {r['failed']:.4g})")
        lines.append(f"| {t} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
