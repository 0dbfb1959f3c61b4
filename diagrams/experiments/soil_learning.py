"""`locosoil soil-estimation`: what the robot learns of the soil under its feet (systems/estimation),
against the truth, and what the leg MPC gains by using it. Parts:

- `soils`: a 3 s trot at 0.5 m/s (the gait from 0.5 s: five stances per foot) on each Table I soft
  soil with eq. 3, on each with eq. 4 (n = 1.3), on two soils held to no one (loose clay's
  stiffnesses / 10 and gravel's x 10, dampers by the square root) and on a slippery sand (mu 0.4,
  below the leg MPC's fixed pyramid). The stiffer soil runs twice: at the paper's 0.5 ms plant
  step, which does not resolve it, and at the step that resolves it as that step resolves gravel
  (`ResolvingStep`). Per case, the worst foot's error of each parameter after
  its third stance and after its last (the walk's end, before the settle: analysis/outcome/
  soil_estimate_metrics.py), against the
  issue's bounds: K_N 10 %, damping 30 %, n 0.1, mu 0.1 where a foot slid (else a correct bound).
- `change`: a trot at 0.5 m/s over sand, then loose clay (x 1.0-2.0 m), then gravel (from 2.0 m):
  per foot and soil entered, the time from its first touchdown there until its stiffness is
  within 10 % for good (the issue's bound: 1 s).
- `adapt`: the walk matrix (diagrams/experiments/walk_matrix.py) with the learnt soil and with the
  fixed model, side by side: foot slip, trunk height rms error, velocity rms error, falls.

Each case is written as it finishes (soil_estimation.json and .md in the output directory), so an
interrupted run keeps what it finished.
"""

import dataclasses
import math
from pathlib import Path

from locosoil.diagrams.experiments.provenance import Provenance

PARTS = ("soils", "change", "adapt")
TROT_SPEED, TROT_TIME, GAIT_START = 0.5, 3.0, 0.5  # m/s, s, s
BOUNDS = {"K_N_rel": 0.10, "damping_rel": 0.30, "n_abs": 0.10, "mu_abs": 0.10}
CHANGE_GROUND = ("{patches: [{soil: loose_clay, x: [1.0, 2.0], y: [-5.0, 5.0]}, "
                 "{soil: gravel, x: [2.0, 6.0], y: [-5.0, 5.0]}], extent_x: [-1.0, 6.5], extent_y: [-2.0, 2.0]}")
CHANGE_TIME = 7.5  # s: 3.25 m of trot from 0.5 s (ramp 1 s), across both boundaries
RECONVERGENCE_BOUND = 1.0  # s


@dataclasses.dataclass(frozen=True)
class SoilCase:
    name: str
    terrain: str
    soil: dict  # SoilOverrides fields
    time_step: float = None  # s, the plant's step; None: the scenario's default (the paper's 0.5 ms)


def ResolvingStep(K_N: float, K_ref: float, h_ref: float) -> float:
    """The largest h_ref / k (k = 1, 2, ...) at which a foot on the spring K_N (N/m) is resolved as
    well as on K_ref at h_ref: omega_n h at most K_ref's (omega_n = sqrt(K / m), the same foot
    mass m, so h <= h_ref sqrt(K_ref / K_N)). Gravel (the stiffest Table I soft soil) at the
    paper's 0.5 ms has omega_n h = 2.5 with the paper robot's lightest foot (0.93 kg); its x 10
    soil needs 0.125 ms (omega_n h 2.0; 7.9 at 0.5 ms: its period of 0.40 ms is under the step,
    and the step's force departs from the soil's law by 49-237 N rms, against a damper term of
    10-62 N)."""
    k = max(1, math.ceil(math.sqrt(K_N / K_ref) - 1e-9))
    return h_ref / k


def SoilCases() -> list:
    from locosoil.diagrams.scenario.schema import PAPER_TIME_STEP
    from locosoil.models.soils.terrains import SOFT_TERRAINS, terrain

    cases = [SoilCase(t, t, {}) for t in SOFT_TERRAINS]
    cases += [SoilCase(f"{t}_eq4", t, {"law": "nonlinear", "n": 1.3}) for t in SOFT_TERRAINS]
    for name, base, scale in (("softer", "loose_clay", 0.1), ("stiffer", "gravel", 10.0)):
        p = terrain(base)
        cases.append(SoilCase(name, base, {"K_N": p.K_N * scale, "K_H": p.K_H * scale, "B_N": p.B_N * math.sqrt(scale),
                                           "B_H": p.B_H * math.sqrt(scale)}))
    stiffer = cases[-1]
    h = ResolvingStep(stiffer.soil["K_N"], terrain("gravel").K_N, PAPER_TIME_STEP)
    cases.append(dataclasses.replace(stiffer, name=f"stiffer_at_{h * 1e3:g}_ms", time_step=h))
    cases.append(SoilCase("slippery_sand", "sand", {"friction": 0.4}))
    return cases


def _worst(errors) -> dict:
    """The worst foot per figure (None where no foot has it)."""
    out = {}
    for key in ("K_N_rel", "damping_rel", "n_abs", "mu_abs"):
        vals = [abs(e[key]) for e in errors if e.get(key) is not None]
        out[key] = max(vals) if vals else None
    bounds = [e for e in errors if e.get("mu_is_bound")]
    out["mu_bounds"] = len(bounds)
    out["mu_bounds_correct"] = all(e["mu_bound_correct"] for e in bounds)
    return out


def _meets(w) -> bool:
    return all(w[k] is not None and w[k] <= b for k, b in BOUNDS.items() if not (k == "mu_abs" and w[k] is None)) \
        and w["mu_bounds_correct"]


def RunSoilCase(case: SoilCase) -> dict:
    from locosoil.analysis.outcome.soil_estimate_metrics import at_stance_end, estimate_error, stance_ends
    from locosoil.systems.soil.soil_estimate import foot_rows
    from locosoil.diagrams.builders.walking import RunWalk, WalkPlan
    from locosoil.diagrams.scenario.schema import Scenario, SoilOverrides

    walk, total = WalkPlan("trot", TROT_SPEED, duration=TROT_TIME, start_time=GAIT_START)
    s = Scenario(terrain=case.terrain, soil=SoilOverrides(**case.soil), duration=total, time_step=case.time_step)
    r, logs = RunWalk(s, walk)
    truth = logs["soil_truths"][0]
    rows = at_stance_end(logs["times"], logs["contact"], logs["soil_estimate"], 3, GAIT_START)
    third = [estimate_error(row, truth) for row in rows if row is not None]
    est = foot_rows(logs["soil_estimate"])  # at the end of each foot's last stance (before the settle)
    end = [estimate_error(est[i, :, stance_ends(logs["contact"][i])[-1]], truth) for i in range(4)
           if len(stance_ends(logs["contact"][i]))]
    w3, we = _worst(third), _worst(end)
    return {"case": case.name, "terrain": case.terrain, "soil": case.soil, "time_step": r.sim_step,
            "truth": dataclasses.asdict(truth),
            "fell": r.fell, "failure": r.failure, "after_three_stances": w3, "at_end": we,
            "meets_targets": bool(not r.fell and len(third) == 4 and _meets(w3) and _meets(we)),
            "soil_estimate": r.soil_estimate["soil_estimate"], **Provenance()}


def RunChange() -> dict:
    from locosoil.diagrams.builders.walking import RunWalk, WalkPlan
    from locosoil.diagrams.scenario.schema import LoadScenario

    walk, total = WalkPlan("trot", TROT_SPEED, duration=CHANGE_TIME, start_time=GAIT_START)
    s = LoadScenario(scenario_text=f"{{terrain: sand, duration: {total}, ground: {CHANGE_GROUND}}}")
    r, _ = RunWalk(s, walk)
    events = r.soil_estimate["soil_estimate_reconvergence"]
    times = [e["time"] for e in events if e["time"] is not None]
    worst = max(times) if times and all(math.isfinite(t) for t in times) else float("nan")
    return {"case": "change", "fell": r.fell, "failure": r.failure, "events": events, "worst": worst,
            "regions": r.soil_estimate["soil_estimate_regions"],
            "meets_targets": bool(not r.fell and times and math.isfinite(worst) and worst <= RECONVERGENCE_BOUND),
            **Provenance()}


def RunAdapt(case) -> dict:
    from locosoil.diagrams.experiments.walk_matrix import RunWalkCase

    on, off = RunWalkCase(case, adapt=True), RunWalkCase(case, adapt=False)
    keys = ("fell", "foot_slip_max", "trunk_height_rms_error", "velocity_rms_error", "speed_error", "meets_targets")
    return {"case": f"adapt_{case.name}", "adapted": {k: on[k] for k in keys}, "fixed": {k: off[k] for k in keys}}


def _run(job):
    import traceback

    kind, arg = job
    try:
        return RunSoilCase(arg) if kind == "soils" else RunChange() if kind == "change" else RunAdapt(arg)
    except Exception as e:  # noqa: BLE001  (a case must not take the report down)
        name = getattr(arg, "name", kind)
        return {"case": name, "error": f"{type(e).__name__}: {e}", "traceback": traceback.format_exc()}


def Jobs(parts) -> list:
    from locosoil.diagrams.experiments.walk_matrix import WalkCases

    jobs = []
    if "soils" in parts:
        jobs += [("soils", c) for c in SoilCases()]
    if "change" in parts:
        jobs.append(("change", None))
    if "adapt" in parts:
        jobs += [("adapt", c) for c in WalkCases()]
    return jobs


def RunSoilLearning(parts=PARTS, workers: int = 2, out_dir=None, stream=None) -> list:
    import sys

    from locosoil.diagrams.experiments.reproduce import PoolResults
    from locosoil.diagrams.experiments.soil_learning_report import WriteReport

    stream = stream or sys.stderr
    jobs = Jobs(parts)
    rows = []
    for i, d in enumerate(PoolResults(_run, [(j,) for j in jobs], workers), start=1):
        rows.append(d)
        stream.write(f"[{i}/{len(jobs)}] {d['case']:<24} " + (d["error"] if "error" in d else
                                                              f"meets targets: {d.get('meets_targets')}") + "\n")
        stream.flush()
        if out_dir is not None:
            WriteReport(Path(out_dir), rows)
    return rows
