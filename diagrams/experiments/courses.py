"""Running a named course (diagrams/scenarios/courses.yaml): its scene and route as a walk, and its
figures against its targets (`RunCourse`, a row of the walking benchmark).

The robot's controllers are the walking loop's, with the leg MPC's friction pyramid at
COURSE_FRICTION on every course. The route: each leg's velocity ramped in over ACCEL_TIME, held for its distance, ramped out; the
next leg starts after `pause` s of stepping in place; the gait stops ACCEL_TIME after the last leg
and the robot settles for SETTLE s. A course meets its targets with no fall, |speed error| within
its bound on every leg and on every soil region the trunk crossed, and each other target it names
(tilt from the ground's attitude, slip per stance, swing feet striking a step's edge).
"""

import math

from locosoil.diagrams.experiments.provenance import Provenance
from locosoil.models.errors import ParameterError

ACCEL_TIME = 1.0  # s
# The leg MPC's friction pyramid on every course, one configuration for all: the robot is not told
# the soils it will cross, so its pyramid is set for the least traction among the catalogues'
# workable soils (dry sand's 0.35: ControllerLegParams' traction rule), not the default 0.6 that
# Table I's soils allow. Measured on the transition course: with 0.6 the trot fell 0.56 m into the
# dry sand (slip 240 mm per stance); with 0.35 it crossed it (+3.6 %, slip 99 mm).
COURSE_FRICTION = 0.35
START_TIME = 0.5  # s, the gait's start
SETTLE = 1.0  # s


def RoutePlan(course):
    """(WalkSettings, duration (s), [(start, stop, speed) per leg]) of a Course."""
    from locosoil.diagrams.builders.walking import MAX_SPEED, WalkSettings
    from locosoil.systems.locomotion.gait_schedule import GaitParams
    from locosoil.systems.locomotion.walking_leg_mpc import CommandSegment, WalkCommand

    if course.gait not in MAX_SPEED or course.gait == "stand":
        raise ParameterError(f"course gait = {course.gait!r} is unknown: allowed trot, pace, walk")
    segments, legs, t = [], [], START_TIME
    for leg in course.legs:
        v = math.hypot(leg.speed, leg.lateral)
        if v > MAX_SPEED[course.gait] + 1e-12:
            raise ParameterError(f"course leg speed = {v:g} m/s is out of range for {course.gait}: allowed up to "
                                 f"{MAX_SPEED[course.gait]:g} m/s")
        stop = t + max(leg.distance / v, ACCEL_TIME)
        segments.append(CommandSegment(speed=leg.speed, lateral=leg.lateral, start_time=t, stop_time=stop))
        legs.append((t, stop, v))
        t = stop + ACCEL_TIME + course.pause
    last = segments[-1].stop_time
    command = WalkCommand(speed=0.0, accel_time=ACCEL_TIME, stop_time=last, segments=segments)  # (the legs)
    holds = {leg.hold_ee for leg in course.legs}
    if len(holds) != 1 or not holds <= {"trunk", "world"}:
        raise ParameterError(f"course legs' hold_ee = {sorted(holds)}: allowed one of trunk, world for the whole course")
    walk = WalkSettings(gait=GaitParams(gait=course.gait, start_time=START_TIME, stop_time=last + ACCEL_TIME),
                        command=command, hold=holds.pop())
    return walk, last + ACCEL_TIME + SETTLE, legs


def CourseScenario(course, duration: float, realism: str = "ideal", seed: int = 0, adapt: bool = True):
    from locosoil.diagrams.scenario.realism import RealismPreset
    from locosoil.diagrams.scenario.schema import Scenario

    s = Scenario(terrain=course.terrain, ground=course.ground, duration=duration,
                 realism=RealismPreset(realism), random_seed=seed)
    s.controller.leg.friction = COURSE_FRICTION
    s.controller.adapt = adapt
    return s


def RunCourse(name: str, realism: str = "ideal", scenario=None, adapt: bool = True) -> tuple:
    """(row dict, logs) of the course `name`: the WalkResult's fields, the speed error per leg, the
    edge strikes, and `meets_targets`; `scenario`: a Scenario to run it in (its terrain and ground
    replaced by the course's), else the course's own."""
    import numpy as np

    from locosoil.analysis.outcome.ground_metrics import edge_strikes
    from locosoil.diagrams.builders.walking import RunWalk
    from locosoil.diagrams.scenario.courses import LoadCourses

    courses = LoadCourses()
    if name not in courses:
        raise ParameterError(f"--course {name!r} is unknown: allowed {', '.join(courses)}")
    course = courses[name]
    walk, total, legs = RoutePlan(course)
    s = CourseScenario(course, total, realism, adapt=adapt)
    if scenario is not None:
        s = scenario
        s.terrain, s.ground, s.duration = course.terrain, course.ground, total
        s.controller.leg.friction = COURSE_FRICTION
    r, logs = RunWalk(s, walk)
    times, state = logs["times"], logs["state"]
    per_leg = []
    for t0, t1, v in legs:
        m = (times >= t0 + ACCEL_TIME) & (times <= t1)
        if m.sum() < 2:
            m = (times >= t0) & (times <= t1 + ACCEL_TIME)
        if m.sum() < 2:  # the walk ended (a fall) before this leg
            per_leg.append({"start": t0, "stop": t1, "speed": v, "mean_speed": float("nan"), "speed_error": float("nan")})
            continue
        k0, k1 = np.where(m)[0][[0, -1]]
        moved = float(np.hypot(state[4, k1] - state[4, k0], state[5, k1] - state[5, k0]))
        speed = moved / max(times[k1] - times[k0], 1e-9)
        per_leg.append({"start": t0, "stop": t1, "speed": v, "mean_speed": speed, "speed_error": (speed - v) / v})
    height_map = logs["ground"].height_map if logs["ground"] is not None else None
    strikes = edge_strikes(times, logs["contact"], logs["contact_state"], height_map)
    d = {"case": f"course_{name}", "course": name, "description": course.description, "realism": realism,
         "soil_scale": 1.0, "K_N": None, **r.to_json(), "legs": per_leg, "edge_strikes": strikes, **Provenance()}
    tg = course.targets
    speed_ok = all(abs(g["speed_error"]) <= tg.speed_error for g in per_leg) and all(
        abs(g["speed_error"]) <= tg.speed_error for g in (r.regions or []) if g["distance"] > 0.5)
    if logs.get("estimated_state") is not None:  # the realistic robot: its estimator against the truth
        from locosoil.analysis.outcome.walking_metrics import estimator_drift

        d["estimator"] = estimator_drift(state, logs["estimated_state"])
    d["meets_targets"] = bool(not r.fell and speed_ok
                              and (tg.tilt_deg is None or r.trunk_tilt_max_deg <= tg.tilt_deg)
                              and (tg.slip_per_stance is None or r.foot_slip_max <= tg.slip_per_stance)
                              and (tg.edge_strikes is None or strikes <= tg.edge_strikes))
    return d, logs
