"""The walking benchmark (`locosoil walk-matrix`): the locomotion issue's cases, each a `RunWalk`
from stand to stand, and their figures against the targets.

Cases: trot at 0.5 m/s, pace at 0.3 m/s and walk at 0.15 m/s, 5 m each, on every soft soil; on
sand a trot turning at 0.3 rad/s (0.3 m/s forward) and a side-step at 0.2 m/s; the stretch trot
at 1.0 m/s for 5 m on every soft soil; a trot at 0.5 m/s on a soil 10x softer than loose clay
(its K_N and K_H / 10). A case meets the targets with no fall, |speed error| <= 5 %, tilt <= 3 deg
and heading drift <= 2 deg.

Cases run in a process pool; each finished case is written at once (walk_matrix.json and
walk_matrix.md in the output directory), so an interrupted run keeps what it finished.
"""

import dataclasses
import json
from pathlib import Path

from locosoil.diagrams.experiments.provenance import Provenance
from locosoil.models.soils.terrains import SOFT_TERRAINS, terrain

TARGET_SPEED_ERROR = 0.05  # relative
TARGET_TILT_DEG = 3.0
TARGET_HEADING_DEG = 2.0
SOFTER = 10.0  # the softest case: loose clay's stiffnesses / SOFTER


@dataclasses.dataclass(frozen=True)
class WalkCase:
    name: str
    terrain: str
    gait: str
    speed: float  # m/s forward
    lateral: float = 0.0  # m/s
    yaw_rate: float = 0.0  # rad/s
    distance: float = None  # m, or
    duration: float = None  # s
    soil_scale: float = 1.0  # the terrain's K_N and K_H x this
    course: str = None  # a named course (diagrams/scenarios/courses.yaml): its scene and route


def WalkCases(courses: bool = False) -> list:
    """The flat-ground cases, or (`courses`) one case per named course."""
    if courses:
        from locosoil.diagrams.scenario.courses import LoadCourses

        return [WalkCase(f"course_{n}", c.terrain, c.gait, c.legs[0].speed, course=n) for n, c in LoadCourses().items()]
    cases = []
    for gait, speed in (("trot", 0.5), ("pace", 0.3), ("walk", 0.15)):
        cases += [WalkCase(f"{gait}_{t}", t, gait, speed, distance=5.0) for t in SOFT_TERRAINS]
    cases.append(WalkCase("turn_sand", "sand", "trot", 0.3, yaw_rate=0.3, duration=8.0))
    cases.append(WalkCase("sidestep_sand", "sand", "trot", 0.0, lateral=0.2, duration=8.0))
    cases += [WalkCase(f"trot1_{t}", t, "trot", 1.0, distance=5.0) for t in SOFT_TERRAINS]
    cases.append(WalkCase("trot_loose_clay_softer", "loose_clay", "trot", 0.5, distance=5.0, soil_scale=1.0 / SOFTER))
    return cases


def RunWalkCase(case: WalkCase, realism: str = "ideal", adapt: bool = True) -> dict:
    """The case's WalkResult fields plus `case`, `realism`, `meets_targets` and, for the softer
    soil, its K_N; `realism`: the preset the robot runs (seed 0); `adapt`: the leg MPC takes the
    learnt soil (scenario.controller.adapt)."""
    from locosoil.diagrams.builders.walking import RunWalk, WalkPlan
    from locosoil.diagrams.scenario.realism import RealismPreset
    from locosoil.diagrams.scenario.schema import Scenario, SoilOverrides

    if case.course is not None:
        from locosoil.diagrams.experiments.courses import RunCourse

        return RunCourse(case.course, realism, adapt=adapt)[0]
    walk, total = WalkPlan(case.gait, case.speed, case.lateral, case.yaw_rate, case.distance, case.duration)
    s = Scenario(terrain=case.terrain, duration=total, realism=RealismPreset(realism))
    s.controller.adapt = adapt
    if case.soil_scale != 1.0:
        p = terrain(case.terrain)
        s.soil = SoilOverrides(K_N=p.K_N * case.soil_scale, K_H=p.K_H * case.soil_scale)
    r, _ = RunWalk(s, walk)
    d = {"case": case.name, "realism": realism, "soil_scale": case.soil_scale, "K_N": s.soil.K_N, **r.to_json(),
         **Provenance()}
    d["meets_targets"] = bool(not r.fell and abs(r.speed_error) <= TARGET_SPEED_ERROR
                              and r.trunk_tilt_max_deg <= TARGET_TILT_DEG
                              and abs(r.heading_error_deg) <= TARGET_HEADING_DEG)
    return d


def _safe(case, realism="ideal", adapt=True):
    import traceback

    try:
        return RunWalkCase(case, realism, adapt)
    except Exception as e:  # noqa: BLE001  (a case must not take the benchmark down)
        return {"case": case.name, "error": f"{type(e).__name__}: {e}", "traceback": traceback.format_exc()}


def RunWalkMatrix(cases=None, workers: int = 2, out_dir=None, stream=None, realism: str = "ideal",
                  adapt: bool = True) -> list:
    import sys

    from locosoil.diagrams.experiments.reproduce import PoolResults

    cases = list(cases or WalkCases())
    stream = stream or sys.stderr
    order = {c.name: i for i, c in enumerate(cases)}
    rows = []
    for i, d in enumerate(PoolResults(_safe, [(c, realism, adapt) for c in cases], workers), start=1):
        rows.append(d)
        rows.sort(key=lambda r: order[r["case"]])
        stream.write(f"[{i}/{len(cases)}] {d['case']:<24} "
                     + (d["error"] if "error" in d else f"meets targets: {d['meets_targets']}") + "\n")
        stream.flush()
        if out_dir is not None:
            _Write(Path(out_dir), rows)
    return rows


def _Write(out: Path, rows) -> None:
    from locosoil.diagrams.experiments.reproduce import AtomicWrite

    AtomicWrite(out / "walk_matrix.json", json.dumps(rows, indent=2))
    AtomicWrite(out / "walk_matrix.md", "# Walking benchmark\n\n" + WalkMatrixTable(rows) + "\n")


def CommandText(d) -> str:
    """The command column: vx, vy (m/s); wz (rad/s), or a course's legs' speeds (m/s; < 0 backwards)."""
    if d.get("legs"):
        return "route " + " / ".join(f"{g['speed']:g}" for g in d["legs"])
    c = d["command"]
    return f"{c['speed']:g}, {c['lateral']:g}; {c['yaw_rate']:g}"


def WalkMatrixTable(rows) -> str:
    """Markdown: one row per case with the issue's figures."""
    head = ("| case | terrain | command (vx, vy m/s; wz rad/s) | travelled (m) | mean speed (m/s) | speed error | "
            "heading drift (deg) | tilt max (deg) | height rms (mm) | slip max (mm) | sinkage max (mm) | "
            "touchdown p50/p99 (ms) | MPC p50/p99 (ms) | RTF | meets targets |")
    lines = [head, "|" + "---|" * 15]
    for d in rows:
        if "error" in d:
            lines.append(f"| {d['case']} | ERROR {d['error']} |" + " |" * 13)
            continue
        fell = " (fell)" if d["fell"] else ""
        if d.get("legs"):  # a course's route: its legs' speeds, and the worst leg's error
            worst = max((g["speed_error"] for g in d["legs"]), key=lambda e: abs(e) if e == e else float("inf"))
            d = {**d, "speed_error": worst, "mean_speed": max(g["mean_speed"] for g in d["legs"])}
        terrain = d["terrain"] + (f" K/{1 / d['soil_scale']:g}" if d["soil_scale"] != 1.0 else "")
        lines.append(
            f"| {d['case']} | {terrain} | {CommandText(d)} | "
            f"{d['distance_travelled']:.2f} | {d['mean_speed']:.3f} | {100 * d['speed_error']:+.1f} % | "
            f"{d['heading_error_deg']:+.2f} | {d['trunk_tilt_max_deg']:.2f} | {1e3 * d['trunk_height_rms_error']:.1f} | "
            f"{1e3 * d['foot_slip_max']:.1f} | {1e3 * d['sinkage_max']:.1f} | "
            f"{d['touchdown_timing_error_ms']['p50']:.0f}/{d['touchdown_timing_error_ms']['p99']:.0f} | "
            f"{d['mpc_solve_ms_p50']:.1f}/{d['mpc_solve_ms_p99']:.1f} | {d['realtime_factor']:.2f} | "
            f"{'yes' if d['meets_targets'] else 'no'}{fell} |")
    return "\n".join(lines)
