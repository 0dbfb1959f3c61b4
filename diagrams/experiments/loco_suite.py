"""The loco-manipulation suite beside Table III (`reproduce --suite loco|all`): per soft soil,
three fetch targets (seeded, spread over distance and bearing), the hold test (the base walks
0.3 m, the gripper held in world) and a 3 m trotting carry of a 2 kg payload the controllers do
not know (the gripper held in the trunk frame).

Cases are `table_iii.ReachCase`s whose `task` says what to run, so `reproduce.RunCases` runs
them in its resumable process pool with `RunLocoCase`; each writes `cases/<case>.json` (last,
atomically), `figures/<case>.png` (the path with its footholds, and the end effector's error
against time) and `replays/<case>.html`. `WriteLocoReport` writes `table_loco.csv/.md`.
"""

import json
import math
import time
import traceback
from pathlib import Path
from typing import List

import numpy as np

from locosoil.diagrams.experiments.reproduce import AtomicWrite, CaseBase, CaseJsonPath, _error_outcome
from locosoil.diagrams.scenario.schema import Scenario
from locosoil.diagrams.experiments.table_iii import ReachCase
from locosoil.models.soils.terrains import SOFT_TERRAINS

LOCO_SEED = 0  # the fetch targets' seed
FETCH_DISTANCE = (1.6, 2.6)  # m, horizontal, from the robot's shoulder
FETCH_SECTORS_DEG = ((-110.0, -45.0), (-20.0, 20.0), (45.0, 110.0))  # one target per bearing sector
FETCH_HEIGHT = (0.9, 1.3)  # m, the band
HOLD = {"gait": "trot", "speed": 0.3, "distance": 0.3}  # the base walks 0.3 m, the gripper held in world
CARRY = {"gait": "trot", "speed": 0.5, "distance": 3.0, "payload": 2.0}  # kg, unknown to the controllers
TARGETS = {"fetch": (1e-3, 5e-3), "hold": (3.5e-3, 10e-3), "carry": (5e-3, 5e-3)}  # m: (target, bar)


def FetchTargets(seed: int = LOCO_SEED, robot=None) -> np.ndarray:
    """Three world targets (3 x 3, m), one per bearing sector, the same on every soil. For a robot
    spec (`robot`), each target's height above the paper robot's standing shoulder is scaled by the
    ratio of the arms' reaches, from this robot's shoulder (the bearings and distances are walks)."""
    from locosoil.models.robots.robot import RobotGeometry

    rng = np.random.default_rng(seed)
    g = RobotGeometry()
    S = g.shoulder_position_standing()
    out = []
    for lo, hi in FETCH_SECTORS_DEG:
        u = rng.random(3)
        b = math.radians(lo + u[0] * (hi - lo))
        r = FETCH_DISTANCE[0] + u[1] * (FETCH_DISTANCE[1] - FETCH_DISTANCE[0])
        z = FETCH_HEIGHT[0] + u[2] * (FETCH_HEIGHT[1] - FETCH_HEIGHT[0])
        out.append(np.round([S[0] + r * math.cos(b), S[1] + r * math.sin(b), z], 4))
    out = np.array(out)
    if robot is not None:
        from locosoil.diagrams.scenario.robot import RobotArm

        arm = RobotArm(robot)
        out[:, 2] = np.round(arm.shoulder[2] + (out[:, 2] - S[2]) * arm.reach / g.arm_reach, 4)
    return out


def RobotWalkTask(task: dict, robot) -> dict:
    """A hold's or carry's task for a robot spec: its speed by the gait's Froude rule, sqrt(l / l_paper)
    (systems/locomotion/walk_gains.py), its payload by the arm's mass (gain_rule's s_a); the paper's
    (`robot` None) as it is."""
    if robot is None:
        return task
    from locosoil.diagrams.scenario.robot import FroudeSpeedScale, RobotSizes
    from locosoil.models.robots.robot import PAPER_SCALES

    out = dict(task, speed=round(task["speed"] * FroudeSpeedScale(robot), 4))
    if "payload" in task:
        out["payload"] = round(task["payload"] * RobotSizes(robot)[0]["arm_mass"] / PAPER_SCALES["arm_mass"], 4)
    return out


def LocoCases(terrains=SOFT_TERRAINS, seed: int = LOCO_SEED, robot: str = None) -> List[ReachCase]:
    """The suite's cases: `<terrain>_fetch<k>` (k = 1..3), `<terrain>_hold`, `<terrain>_carry`;
    `robot` a built-in name or a spec file (None: the paper's), its targets and tasks scaled to it.
    The hold and the carry keep the gripper's whole pose (target_rpy: its standing orientation,
    scenario.robot.RobotGripperRpy; the issue's bar is 5 mm and 3 deg)."""
    from locosoil.diagrams.scenario.robot import RobotGripperRpy
    from locosoil.models.robots.spec import DEFAULT_ROBOT, LoadRobotSpec

    spec = LoadRobotSpec(robot) if robot not in (None, DEFAULT_ROBOT) else None
    name = robot if spec is not None else DEFAULT_ROBOT
    cases = []
    targets = FetchTargets(seed, spec)
    hold, carry = RobotWalkTask(HOLD, spec), RobotWalkTask(CARRY, spec)
    rpy = RobotGripperRpy(spec)
    for t in terrains:
        for k, p in enumerate(targets, start=1):
            cases.append(ReachCase(f"{t}_fetch{k}", Scenario(robot=name, terrain=t, target=p.tolist(), random_seed=seed),
                                   task=json.dumps({"kind": "fetch", "target": p.tolist()})))
        cases.append(ReachCase(f"{t}_hold", Scenario(robot=name, terrain=t, target_rpy=rpy),
                               task=json.dumps({"kind": "hold", **hold})))
        cases.append(ReachCase(f"{t}_carry", Scenario(robot=name, terrain=t, payload=carry["payload"], target_rpy=rpy),
                               task=json.dumps({"kind": "carry", **carry})))
    return cases


def _run_fetch(case, task):
    from locosoil.diagrams.builders.fetch import PlanFetch, RunFetch
    from locosoil.diagrams.builders.realistic_robot import ControllerGeometry
    from locosoil.diagrams.scenario.robot import ControllerModelError, ScenarioRobot

    plan = PlanFetch(task["target"], ControllerGeometry(case.scenario), robot=ScenarioRobot(case.scenario),
                     model_error=ControllerModelError(case.scenario))  # its own model plans
    r, logs = RunFetch(case.scenario, plan)
    d = r.to_json()
    p = np.asarray(plan.target)
    err = np.linalg.norm(logs["end_effector_position"] - p[:, None], axis=0)
    d.update(score=float(max(r.error_abs)),
             summary=f"fetch max |err| {1e3 * max(r.error_abs):.2e} mm, time to target "
                     + ("never" if r.time_to_target is None else f"{r.time_to_target:.2f} s"))
    return d, logs, (err, "|p_WE - p_WT|", plan.target, plan.reach_time)


def _run_walk(case, task):
    import dataclasses

    from locosoil.analysis.outcome import walking_metrics as wm
    from locosoil.diagrams.builders.walking import RunWalk, WalkPlan

    hold = "world" if task["kind"] == "hold" else "trunk"
    walk, total = WalkPlan(task["gait"], task["speed"], distance=task["distance"], hold=hold)
    r, logs = RunWalk(dataclasses.replace(case.scenario, duration=total), walk)
    d = r.to_json()
    dev, _ = wm.end_effector_deviation_series(logs["plant"], logs["state"], hold)
    logs["end_effector_position"] = None
    d.update(score=r.ee_deviation_max,
             summary=f"{task['kind']} deviation max {1e3 * r.ee_deviation_max:.2f} mm, rms "
                     f"{1e3 * r.ee_deviation_rms:.2f} mm")
    label = "gripper from its held point, " + ("world" if hold == "world" else "trunk frame")
    return d, logs, (np.where(logs["times"] >= walk.gait.start_time, dev, np.nan), label, None, None)


def RunLocoCase(case: ReachCase, out_dir, replay: bool = True, figures: bool = True) -> dict:
    """Runs one loco-manipulation case (RunCases's runner) and writes its files; returns its
    outcome: the run's result fields plus `case`, `kind`, `task`, `score` (m: the fetch's worst
    axis, or the gripper's largest deviation), `target`/`bar` (m: the issue's), `meets_target`."""
    from locosoil.analysis.figures import plots
    from locosoil.analysis.figures.walking_plots import PlotPathAndError

    out_dir = Path(out_dir)
    t0 = time.perf_counter()
    task = json.loads(case.task)
    base = {**CaseBase(case), "kind": task["kind"]}
    try:
        d, logs, (err, label, target, mark) = (_run_fetch if task["kind"] == "fetch" else _run_walk)(case, task)
        goal, bar = TARGETS[task["kind"]]
        d.update(base, target_m=goal, bar_m=bar, meets_target=bool(d["score"] <= goal and not d["fell"]))
        # Success: no fall and the score within the bar (a fetch also within it per axis; a walk's
        # speed is not the case's point: a 0.3 m walk is too short for a steady part).
        ok = d["success"] if task["kind"] == "fetch" else not d["fell"] and d["trunk_tilt_max_deg"] <= 10.0
        d["success"] = bool(ok and d["score"] <= bar)
        if not d["success"] and not d.get("failure"):
            d["failure"] = f"{1e3 * d['score']:.2f} mm, beyond the {1e3 * bar:g} mm bar"
        if figures:
            plots.SaveFigure(PlotPathAndError(logs, logs["times"], err, label, f"{case.name}: {d['summary']}", target,
                                              mark), out_dir / "figures" / f"{case.name}.png")
        if replay:
            from locosoil.diagrams.builders.replay import WriteReplay

            extra = {"robot": logs.get("robot")}
            if logs.get("footprints") is not None:
                extra.update(footprints=logs["footprints"], foot_radius=logs["foot_radius"])
            WriteReplay(out_dir / "replays" / f"{case.name}.html", logs["times"], logs["state"], target,
                        case.scenario.terrain, logs.get("end_effector_position"), **extra)
    except Exception as e:  # noqa: BLE001  (a case must not take the suite down)
        return _error_outcome(case, out_dir, f"{type(e).__name__}: {e}", traceback.format_exc(),
                              time.perf_counter() - t0)
    d["wall_time"] = time.perf_counter() - t0
    AtomicWrite(CaseJsonPath(out_dir, case.name), json.dumps(d, indent=2))
    return d


def WriteLocoReport(rows: List[dict], out_dir) -> dict:
    """table_loco.csv and table_loco.md of the suite's rows."""
    from locosoil.analysis.reports.loco_report import LocoCsv, LocoMarkdown

    out_dir = Path(out_dir)
    csv_path, md_path = out_dir / "table_loco.csv", out_dir / "table_loco.md"
    AtomicWrite(csv_path, LocoCsv(rows))
    AtomicWrite(md_path, "# Loco-manipulation suite\n\n" + LocoMarkdown(rows))
    return {"csv": csv_path, "md": md_path}


def RunAnyCase(case: ReachCase, out_dir, replay: bool = True, figures: bool = True) -> dict:
    """RunCases's runner for a mixed list: a reach case (task None) by reproduce.RunCase, a
    loco-manipulation case by RunLocoCase."""
    from locosoil.diagrams.experiments.reproduce import RunCase

    return (RunCase if case.task is None else RunLocoCase)(case, out_dir, replay, figures)
