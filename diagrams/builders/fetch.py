"""Fetch: a world target beyond the arm's reach. The robot plans a stance from which the target
lies in the region the paper's Table III targets span, turns in place to face it, trots there,
stops, and reaches with the arm MPC while the leg MPC holds the trunk (the walking loop's stand,
the same LegForceMpc as Table III's).

`PlanFetch(target)` checks and plans (one-line ParameterError for a target it cannot fetch);
`RunFetch(scenario, plan)` simulates it and returns (FetchResult, logs).

The stance. The robot starts standing at the origin, facing +x. The stance puts the shoulder
STANCE_REACH from the target, the target straight ahead (azimuth 0 in the trunk frame): the
paper's twelve targets lie 1.05-1.23 m from the shoulder, azimuth -20..15 deg. Its height is
allowed where the elevation from the stance's shoulder is within FETCH_ELEVATION_DEG, and the
arm's inverse kinematics (models.robots.robot.ArmInverseKinematics) must solve there.

The route. One WalkCommand of two segments, each ramped in and out over `accel_time`: a turn in
place by the target's bearing (skipped within TURN_TOLERANCE_DEG: the reach covers the azimuth),
then a straight trot to the stance (backwards, slower, when the target is nearer than the stance
distance). The leg MPC's reference integrates the route tick by tick; the arm carries the gripper
in the trunk frame until `reach_time`, when its target becomes the world target.
"""

import dataclasses
import math
from typing import Optional

import numpy as np

from locosoil.models.robots.spec import DEFAULT_ROBOT
from locosoil.analysis.outcome import metrics
from locosoil.diagrams.builders.walking import RunWalk, WalkSettings
from locosoil.models.robots.robot import ArmInverseKinematics, RobotGeometry
from locosoil.models.errors import ParameterError
from locosoil.systems.locomotion.gait_schedule import GaitParams, GaitSchedule
from locosoil.systems.locomotion.walking_leg_mpc import CommandSegment, WalkCommand, reference_path

FETCH_MAX_DISTANCE = 5.0  # m, the target's horizontal distance from the robot's start
STANCE_REACH = 1.10  # m, shoulder to target at the stance: the middle of the paper's 1.05-1.23 m
FETCH_ELEVATION_DEG = (-15.0, 30.0)  # the target's elevation above the stance's shoulder
TURN_RATE = 0.5  # rad/s; measured on sand, a trot turns in place at 0.5 (heading error 0.2 deg),
# at 0.8 it tilts 25 deg
TURN_TOLERANCE_DEG = 10.0  # a bearing within this is not turned to
FORWARD_SPEED = 0.5  # m/s, the trot of the walking goldens
BACKWARD_SPEED = 0.25  # m/s
MIN_WALK = 0.02  # m: a shorter walk is not walked
ACCEL_TIME = 1.0  # s, each segment's ramp in and out
START_TIME = 0.5  # s standing before the gait starts
REACH_DELAY = 0.25  # s after the gait stops (the last swing feet down) before the reach starts
REACH_TIME = 2.5  # s simulated after the reach starts: Table III's cases settle within 5 mm by 1.4 s
ERROR_BAR = 5e-3  # m per axis: success (the bar, the paper's best stance case)


@dataclasses.dataclass
class FetchPlan:
    target: list  # m, p_WT
    stance_pose: list  # [x (m), y (m), yaw (rad)] of the trunk, as the leg MPC's reference ends
    turn: float  # rad, the turn in place (0: none)
    walk_distance: float  # m along the new heading (negative: backwards)
    walk: WalkSettings  # the gait, the route, the arm's switch to the target
    reach_time: float  # s, when the arm's target becomes p_WT
    duration: float  # s to simulate


def _refuse(target, why: str, allowed: str):
    raise ParameterError(f"--target = {np.round(np.asarray(target, float), 4).tolist()} {why}: allowed {allowed}")


def _segment(amount: float, rate: float, accel_time: float):
    """(duration, rate scale) of a segment that covers `amount` (rad or m) at `rate` (per s) with
    ramps of accel_time: the ramp's area is the duration d when d >= accel_time, else the
    triangle's (d + accel_time)^2 / (4 accel_time); below a quarter ramp the rate is lowered."""
    a, need = accel_time, amount / rate
    if need >= a:
        return need, 1.0
    if need >= a / 4:
        return 2.0 * math.sqrt(a * need) - a, 1.0
    return 0.0, need / (a / 4)


def _ArmOf(geometry, robot, model_error=None):
    """(standing shoulder p_WS (m), the shoulder's offset from the trunk's centre (x, y, m), the
    stance's shoulder-to-target distance (m), the speed scale, the IK check (p_WT, p_WS) -> None or
    why not) of the paper robot's `geometry` or of a robot spec: another robot stands as far from
    the target, in its arm's reach, as the paper robot does in its own (1.10 of 1.80 m) and walks at
    the paper's speeds by the gait's Froude rule (systems/locomotion/walk_gains.py)."""
    if robot is None:
        def ik(p, p_WS, turn):  # the closed form turns its base joint: any heading
            try:
                ArmInverseKinematics(p, geometry, p_WS=p_WS)
            except ValueError as e:
                return str(e)
            return None
        shoulder = geometry.shoulder_position_standing()
        return shoulder, np.asarray(geometry.arm_mount[0:2], float), STANCE_REACH, 1.0, ik
    from locosoil.diagrams.scenario.robot import FroudeSpeedScale, RobotArm
    from locosoil.models.robots.robot import PAPER_SCALES

    arm = RobotArm(robot, model_error)  # the controllers' own model of the arm

    def ik(p, p_WS, turn):  # the target's offset from the stance's shoulder, in the stance's heading
        c, s = math.cos(turn), math.sin(turn)
        d = p - p_WS
        d_S = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]])
        return None if arm.solve_ik(arm.shoulder + d_S) is not None else "no arm pose within its joint limits"
    stance_reach = STANCE_REACH * arm.reach / PAPER_SCALES["arm_reach"]
    return arm.shoulder, arm.shoulder[0:2].copy(), stance_reach, FroudeSpeedScale(robot), ik


def _PoseReachable(robot, d, turn: float, R_WT, model_error=None) -> bool:
    """Whether the arm of `robot` (None: the paper's spec) reaches the offset d (m, world) from its
    shoulder with the gripper at R_WT, the trunk standing turned by `turn` (rad)."""
    from locosoil.diagrams.scenario.robot import RobotArm
    from locosoil.models.robots.spec import LoadRobotSpec

    arm = RobotArm(robot, model_error) if robot is not None else RobotArm(LoadRobotSpec(DEFAULT_ROBOT))
    c, s = math.cos(turn), math.sin(turn)
    R_SW = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])  # world into the stance's heading
    return arm.solve_ik(arm.shoulder + R_SW @ d, R_SW @ np.asarray(R_WT, float)) is not None


def PlanFetch(target, geometry: RobotGeometry = RobotGeometry(), period: float = 0.02, robot=None,
              R_WT=None, model_error=None) -> FetchPlan:
    """The stance and the route for a world target; ParameterError when it cannot be fetched.
    `robot`: a RobotSpec (its arm's workspace, models.robots.workspace), or None: the paper's
    `geometry` (its arm's closed-form inverse kinematics). R_WT (3 x 3): the gripper's orientation
    at the target (scenario.target_rpy), checked by the spec's inverse kinematics from the stance.
    `model_error`: a spec robot's controllers' model error (scenario.robot.ControllerModelError),
    whose arm plans, as the paper robot's perturbed `geometry` does."""
    p = np.asarray(target, float).reshape(-1)
    if p.size != 3 or not np.all(np.isfinite(p)):
        raise ParameterError(f"--target = {list(target)!r} is not a point: allowed three finite numbers (m, world)")
    shoulder, mount, stance_reach, speed_scale, arm_ik = _ArmOf(geometry, robot, model_error)
    distance = float(np.hypot(p[0] - shoulder[0], p[1] - shoulder[1]))
    if distance > FETCH_MAX_DISTANCE:
        _refuse(p, f"is {distance:.2f} m away", f"up to {FETCH_MAX_DISTANCE:g} m from the robot (horizontal)")
    dz = float(p[2] - shoulder[2])
    lo, hi = (shoulder[2] + stance_reach * math.sin(math.radians(e)) for e in FETCH_ELEVATION_DEG)
    if not lo <= p[2] <= hi:
        _refuse(p, "is " + ("too high" if p[2] > hi else "too low") + " to reach from a stance",
                f"heights {lo:.3f} to {hi:.3f} m (elevation {FETCH_ELEVATION_DEG[0]:g} to "
                f"{FETCH_ELEVATION_DEG[1]:g} deg at {stance_reach:.3g} m from the shoulder)")
    r = math.sqrt(stance_reach**2 - dz * dz)  # horizontal shoulder-to-target distance at the stance
    bearing = math.atan2(p[1] - shoulder[1], p[0] - shoulder[0]) if distance > 1e-9 else 0.0
    turn = bearing if abs(math.degrees(bearing)) > TURN_TOLERANCE_DEG else 0.0
    u = np.array([math.cos(bearing), math.sin(bearing)])
    c, s = math.cos(turn), math.sin(turn)
    shoulder_xy = p[0:2] - r * u  # the stance's shoulder
    stance_xy = shoulder_xy - np.array([c * mount[0] - s * mount[1], s * mount[0] + c * mount[1]])
    d_W = stance_xy  # from the start: the trunk's centre at the origin
    d_H = np.array([c * d_W[0] + s * d_W[1], -s * d_W[0] + c * d_W[1]])  # in the heading after the turn
    walk_distance = float(np.linalg.norm(d_H)) * (1.0 if d_H[0] >= 0 else -1.0)
    a, segments, t = ACCEL_TIME, [], START_TIME
    if turn != 0.0:
        dur, scale = _segment(abs(turn), TURN_RATE, a)
        segments.append(CommandSegment(yaw_rate=scale * math.copysign(TURN_RATE, turn), start_time=t,
                                       stop_time=t + dur))
        t += dur + a
    if abs(walk_distance) >= MIN_WALK:
        speed = speed_scale * (FORWARD_SPEED if walk_distance > 0 else BACKWARD_SPEED)
        dur, scale = _segment(abs(walk_distance), speed, a)
        v = scale * speed * d_H / float(np.linalg.norm(d_H))
        segments.append(CommandSegment(speed=float(v[0]), lateral=float(v[1]), start_time=t, stop_time=t + dur))
        t += dur
    if segments:
        command = WalkCommand(speed=0.0, lateral=0.0, yaw_rate=0.0, accel_time=a,
                              stop_time=segments[-1].stop_time, segments=segments)
        gait = GaitParams(gait="trot", start_time=START_TIME, stop_time=segments[-1].stop_time + a)
        reach_time = gait.stop_time + GaitSchedule(gait).period / 2 + REACH_DELAY
    else:  # already in place: stand and reach
        command = WalkCommand(speed=0.0, lateral=0.0, yaw_rate=0.0, stop_time=0.0)
        gait = GaitParams(gait="stand")
        reach_time = START_TIME
    reach_time = round(reach_time / period) * period  # on a controller tick
    why = arm_ik(p, np.array([shoulder_xy[0], shoulder_xy[1], shoulder[2]]), turn)
    if why is not None:
        _refuse(p, f"has no arm inverse kinematics from its stance ({why})", "a target within the arm's reach")
    if R_WT is not None and not _PoseReachable(robot, p - [shoulder_xy[0], shoulder_xy[1], shoulder[2]], turn, R_WT,
                                               model_error):
        raise ParameterError("target_rpy is unreachable at the fetch's target from its stance: no arm pose within "
                             "the joint limits turns the gripper so; allowed an orientation the inverse kinematics solves")
    _, path = reference_path(command, START_TIME, period, reach_time)
    walk = WalkSettings(gait=gait, command=command, hold="trunk", reach=(reach_time, p.tolist()))
    return FetchPlan(target=p.tolist(), stance_pose=path[-1].tolist(), turn=float(turn),
                     walk_distance=walk_distance, walk=walk, reach_time=float(reach_time),
                     duration=float(reach_time + REACH_TIME))


@dataclasses.dataclass
class FetchResult:
    terrain: str
    target: list  # m, world
    ee_final: list  # m, the mean over the last 0.5 s
    error_abs: list  # m per axis, mean over the last 0.5 s vs the target
    error_norm: float  # m
    settle_time: Optional[float]  # s after the reach starts until the error stays under 5 mm (None: never)
    time_to_target: Optional[float]  # s from the start of the run until the error stays under 5 mm
    distance_walked: float  # m, the trunk's horizontal path length
    turn_deg: float  # the planned turn in place
    stance_pose: dict  # planned and actual [x (m), y (m), yaw (deg)] of the trunk when the reach starts
    trunk_tilt_max_deg: float
    sinkage_max: float  # m
    foot_slip_max: float  # m per stance
    mpc_solve_ms_p50: float  # the leg MPC
    mpc_solve_ms_p99: float
    mpc_solve_ms: dict  # per MPC ("leg", "arm"): {p50, p99, max} of the solve's wall time (ms)
    deadline_misses: dict  # per MPC: ticks whose solve took longer than the tick (20 ms)
    realtime_factor: float
    sim_step: float  # s
    duration: float  # s simulated
    fell: bool
    success: bool  # no fall and every axis within ERROR_BAR
    failure: Optional[str] = None
    robot: str = DEFAULT_ROBOT  # the robot spec (a built-in name or a spec file)
    target_rpy: Optional[list] = None  # deg, the gripper's orientation at the target (None: the point alone)
    orientation_error_deg: Optional[float] = None  # deg, the angle from it, mean over the last 0.5 s

    def to_json(self) -> dict:
        return dataclasses.asdict(self)


def _finite_or_none(x):
    return float(x) if x is not None and np.isfinite(x) else None


def RunFetch(scenario, plan: FetchPlan) -> tuple:
    """Simulates the plan (scenario.duration is set to plan.duration); returns (FetchResult, logs)."""
    from locosoil.analysis.outcome import walking_metrics as wm

    scenario = dataclasses.replace(scenario, duration=plan.duration)
    walk_result, logs = RunWalk(scenario, plan.walk)
    times, state = logs["times"], logs["state"]
    ee = metrics.end_effector_positions(logs["plant"], state)
    logs["end_effector_position"] = ee
    target = np.asarray(plan.target)
    err = metrics.steady_state_error(times, ee, target)
    reaching = times >= plan.reach_time
    t_in = metrics.settle_time(times[reaching], ee[:, reaching], target) if reaching.any() else float("inf")
    yaw = wm.heading(state)
    k = min(int(np.searchsorted(times, plan.reach_time)), len(times) - 1)
    planned = plan.stance_pose
    step = np.diff(state[4:6], axis=1)
    fell = walk_result.fell
    failure = walk_result.failure
    success = bool(not fell and np.all(err <= ERROR_BAR))
    if failure is None and not success:
        failure = f"the end effector is {1e3 * float(err.max()):.2f} mm off the target on an axis (bar " \
                  f"{1e3 * ERROR_BAR:g} mm)"
    result = FetchResult(
        terrain=walk_result.terrain, target=plan.target, ee_final=metrics.window_mean(times, ee, 0.5).tolist(),
        error_abs=err.tolist(), error_norm=float(np.linalg.norm(err)),
        settle_time=_finite_or_none(t_in - plan.reach_time), time_to_target=_finite_or_none(t_in),
        distance_walked=float(np.sum(np.hypot(step[0], step[1]))), turn_deg=math.degrees(plan.turn),
        stance_pose={"planned": [planned[0], planned[1], math.degrees(planned[2])],
                     "actual": [float(state[4, k]), float(state[5, k]), math.degrees(float(yaw[k]))]},
        trunk_tilt_max_deg=walk_result.trunk_tilt_max_deg, sinkage_max=walk_result.sinkage_max,
        foot_slip_max=walk_result.foot_slip_max, mpc_solve_ms_p50=walk_result.mpc_solve_ms_p50,
        mpc_solve_ms_p99=walk_result.mpc_solve_ms_p99, mpc_solve_ms=walk_result.mpc_solve_ms,
        deadline_misses=walk_result.deadline_misses, realtime_factor=walk_result.realtime_factor,
        sim_step=walk_result.sim_step, duration=walk_result.duration, fell=fell, success=success, failure=failure,
        robot=scenario.robot, target_rpy=scenario.target_rpy)
    if scenario.target_rpy is not None:
        from locosoil.diagrams.builders.closed_loop import ScenarioOrientation

        angle = metrics.end_effector_rotation_errors(logs["plant"], state, ScenarioOrientation(scenario, check=False))
        result.orientation_error_deg = float(np.degrees(metrics.window_mean(times, angle[None, :], 0.5)[0]))
    return result, logs
