"""The walking closed loop: station + walking leg-force MPC (contact schedule in its horizon) +
swing-leg controller + arm MPC holding the gripper in the trunk frame + whole-body command.

`MakeWalkingLoop(scenario, walk)` wires it (ports as the reach loop's, less the `target` input:
the arm's target is the gripper's standing position in the trunk frame); `RunWalk` simulates it
and summarizes the walk (`WalkResult`).
"""

import dataclasses
import math
import time
from typing import Optional

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder

from locosoil.models.robots.spec import DEFAULT_ROBOT
from locosoil.diagrams.builders.blas_threads import OneBlasThread
from locosoil.analysis.outcome import metrics
from locosoil.diagrams.builders.closed_loop import LOG_PERIOD, AddWholeBodyCommand, ScenarioOrientation
from locosoil.diagrams.scenario.robot import RobotFallHeight, RobotWalk, ScenarioRobot
from locosoil.diagrams.builders.realistic_robot import (AddRealism, ControllerRobot, ControllerSoil, ControllerTerrain,
                                                        MpcOutput)
from locosoil.diagrams.builders.soil_estimation import AddSoilEstimator
from locosoil.diagrams.scenario.schema import Scenario
from locosoil.diagrams.builders.station import GRAVITY, AddLoggers, MakeStation
from locosoil.models.robots.robot import END_EFFECTOR, floating_body
from locosoil.systems.multibody.serial_leg import NominalFeet, RobotLegs, StandingFeet
from locosoil.systems.control.arm_impedance import ArmImpedance, ArmImpedanceParams
from locosoil.systems.control.arm_motion_mpc import ArmMotionMpc
from locosoil.systems.control.whole_body_command import WholeBodyCommandGains
from locosoil.systems.locomotion.gait_schedule import GaitParams, GaitSchedule
from locosoil.systems.control.linear_mpc import MpcHorizon
from locosoil.systems.locomotion.step_trigger import StepTrigger, StepTriggerParams
from locosoil.systems.locomotion.swing_leg_controller import SwingLegController, SwingParams
from locosoil.systems.locomotion.trunk_frame_target import TrunkFrameTarget
from locosoil.systems.locomotion.walk_gains import CONTROL_HORIZON, GaitLegParams, GaitModelsNextStance, WalkingArmParams
from locosoil.systems.locomotion.walking_leg_mpc import WalkCommand, WalkingLegMpc


@dataclasses.dataclass
class WalkSettings:
    gait: GaitParams = dataclasses.field(default_factory=GaitParams)  # the gait and its timing
    command: WalkCommand = dataclasses.field(default_factory=WalkCommand)  # the velocity command
    swing: SwingParams = dataclasses.field(default_factory=SwingParams)  # the swing legs
    control_horizon: int = None  # moves of the leg MPC; None: the gait's (CONTROL_HORIZON)
    f_max: float = 600.0  # N per foot while walking (a stance pair carries the weight, 2 x 370 N)
    hold: str = "trunk"  # the gripper held fixed in the trunk frame (carry) or in "world" (hold while walking)
    reach: Optional[tuple] = None  # (t_reach (s), p_WT (3, m, world)): from t_reach the arm reaches p_WT (fetch)
    # The gripper held (carry or hold, until a fetch's reach) also by an operational-space
    # impedance at 1 kHz under the arm MPC (systems.control.arm_impedance); None: the MPC alone.
    impedance: Optional[ArmImpedanceParams] = dataclasses.field(default_factory=ArmImpedanceParams)
    # Push recovery: a StepTrigger starts and stops the gait's clock (the gait's own start_time and
    # stop_time unused) when the capture point leaves the trunk; None: the gait's own clock.
    step_trigger: Optional[StepTriggerParams] = None


def MakeWalkingLoop(scenario: Scenario, walk: WalkSettings):
    """Returns (diagram, info, loggers, schedule). Another robot than the paper's walks with the
    walk's settings scaled by the gain rule (RobotWalk)."""
    robot, config, walk = RobotWalk(scenario, walk)
    builder = DiagramBuilder()
    station, info = MakeStation(scenario, allow_height_map=True, robot=robot)
    builder.AddSystem(station)
    terrain = ControllerTerrain(scenario, info)  # the ground's shape the controllers see
    plant, radii, mass = ControllerRobot(scenario, robot)  # what the controllers believe the robot is
    schedule = GaitSchedule(walk.gait)
    model_soil = ControllerSoil(scenario)
    ref_depth = model_soil.static_sinkage(mass * GRAVITY / 4)
    h = config.leg.horizon
    nc = walk.control_horizon or CONTROL_HORIZON[walk.gait.gait]
    leg_params = GaitLegParams(dataclasses.replace(config.leg, horizon=MpcHorizon(h.period, h.prediction, nc),
                                                   f_max=walk.f_max), walk.gait.gait)
    leg = builder.AddSystem(WalkingLegMpc(plant, leg_params, model_soil, ref_depth, schedule, walk.command, terrain,
                                          radii, next_stance=GaitModelsNextStance(walk.gait.gait)))
    leg.set_name("leg_force_mpc")
    pose = scenario.target_rpy is not None  # the gripper's whole pose (ArmMotionMpc's `pose`)
    damping = WholeBodyCommandGains.Of(plant, config.command, wrist_pd=False).ArmDamping(plant) if pose else None
    # The arm holding its gripper in world while the base walks takes walking's observer (walk_gains);
    # in the trunk frame (a carry, any walk) and in a fetch's reach it keeps the reach's.
    arm_params = WalkingArmParams(config.arm) if walk.hold == "world" and walk.reach is None else config.arm
    arm = builder.AddSystem(ArmMotionMpc(plant, arm_params, pose=pose, joint_damping=damping))
    arm.set_name("arm_motion_mpc")
    # Where the nominal robot stands (a spec's stance); the paper robot stands on its hips, NominalFeet's.
    stance = StandingFeet(plant) if robot is not None else None
    swing = builder.AddSystem(SwingLegController(plant, schedule, walk.command, walk.swing, terrain, radii, stance))
    swing.set_name("swing_leg_controller")
    ctx = plant.CreateDefaultContext()
    X_WB = floating_body(plant).EvalPoseInWorld(ctx)
    X_WE = plant.GetFrameByName(END_EFFECTOR).CalcPoseInWorld(ctx)
    if walk.hold not in ("trunk", "world"):
        raise ValueError(f"hold = {walk.hold!r} is unknown: allowed trunk, world")
    # The gripper's standing point, fixed in the trunk frame (carry) or in world (hold): in world
    # it is the trunk-frame point with the trunk frozen where it starts. With its pose, the
    # orientation held is target_rpy (as the trunk stands at the start), or in a fetch its standing
    # one until the reach, which turns it to target_rpy.
    p_BT, R_BT, then = X_WB.inverse().multiply(X_WE.translation()), None, walk.reach
    if pose:
        R_WT = ScenarioOrientation(scenario, check=False)  # a fetch's planner checks it from its stance
        R_BT = X_WB.rotation().inverse().matrix() @ (X_WE.rotation().matrix() if then else R_WT)
        then = then and (*then[:2], R_WT)
    target = builder.AddSystem(TrunkFrameTarget(p_BT, plant.num_positions(), plant.num_velocities(),
                                                frozen=walk.hold == "world", then=then, R_BT=R_BT))
    target.set_name("arm_target")
    cmd = AddWholeBodyCommand(builder, plant, config.command, wrist_pd=not pose)
    state = station.GetOutputPort("state")  # the true state (logged)
    real = None
    if not scenario.realism.is_ideal():  # the controllers read the sensors' state; the camera serves a reach
        real = AddRealism(builder, station, info, scenario, plant, contact=swing.GetOutputPort("contact"),
                          camera=walk.reach is not None, camera_start=walk.reach[0] if walk.reach else 0.0,
                          terrain=terrain, legs=None if robot is None else RobotLegs(plant, radii))
    measured = real.measured if real is not None else state
    for port in (leg.GetInputPort("state"), arm.GetInputPort("state"), swing.GetInputPort("state"),
                 cmd.GetInputPort("state"), target.GetInputPort("state")):
        builder.Connect(measured, port)
    if real is not None and real.arm_target is not None:  # a fetch's reach, closed by the camera
        from pydrake.systems.primitives import ConstantVectorSource

        seen = builder.AddNamedSystem("fetch_target", ConstantVectorSource(np.asarray(walk.reach[1], float)))
        builder.Connect(target.GetOutputPort("target"), real.target_inputs[0])
        for port in real.target_inputs[1:]:
            builder.Connect(seen.get_output_port(), port)
        builder.Connect(real.arm_target, arm.GetInputPort("target"))
    else:
        builder.Connect(target.GetOutputPort("target"), arm.GetInputPort("target"))
    builder.Connect(target.GetOutputPort("target_velocity"), arm.GetInputPort("target_velocity"))
    held = [arm]
    builder.Connect(MpcOutput(builder, scenario, leg, "leg_torque", info.time_step), swing.GetInputPort("mpc_leg_torque"))
    builder.Connect(swing.GetOutputPort("contact"), leg.GetInputPort("contact"))
    builder.Connect(swing.GetOutputPort("leg_torque"), cmd.GetInputPort("leg_torque"))
    logged = {}
    if walk.step_trigger is not None:
        trigger = builder.AddSystem(StepTrigger(plant.num_positions(), plant.num_velocities(), schedule.period,
                                                walk.step_trigger))
        trigger.set_name("step_trigger")
        builder.Connect(measured, trigger.GetInputPort("state"))
        for port in (leg.GetInputPort("gait_clock"), swing.GetInputPort("gait_clock")):
            builder.Connect(trigger.GetOutputPort("gait_clock"), port)
        logged["gait_clock"] = trigger.GetOutputPort("gait_clock")
    arm_torque = MpcOutput(builder, scenario, arm, "arm_torque", info.time_step)
    if walk.impedance is not None and walk.reach is None:
        imp = builder.AddSystem(ArmImpedance(plant, walk.impedance, pose=pose))
        imp.set_name("arm_impedance")
        held.append(imp)
        add = builder.AddSystem(Adder(2, arm_torque.size()))
        add.set_name("arm_torque_sum")
        builder.Connect(measured, imp.GetInputPort("state"))
        builder.Connect(target.GetOutputPort("target"), imp.GetInputPort("target"))
        builder.Connect(target.GetOutputPort("target_velocity"), imp.GetInputPort("target_velocity"))
        builder.Connect(arm_torque, add.get_input_port(0))
        builder.Connect(imp.GetOutputPort("arm_torque"), add.get_input_port(1))
        arm_torque = add.get_output_port()
    for system in held if pose else ():
        for name in ("target_orientation", "target_angular_velocity"):
            builder.Connect(target.GetOutputPort(name), system.GetInputPort(name))
    builder.Connect(arm_torque, cmd.GetInputPort("arm_torque"))
    builder.Connect(cmd.GetOutputPort("actuation"), real.actuation if real is not None else station.GetInputPort("actuation"))
    sensed = real.applied_torque if real is not None else None  # the actuators' torque, or the command's
    estimator = AddSoilEstimator(builder, plant, info.time_step, terrain, measured, swing.GetOutputPort("contact"),
                                 sensed or cmd.GetOutputPort("actuation"),
                                 None if sensed else WholeBodyCommandGains.Of(plant, config.command, not pose).K,
                                 legs=RobotLegs(plant, radii))
    logged["soil_estimate"] = estimator.GetOutputPort("soil_estimate")
    for port in (swing.GetInputPort("foot_forces"), real and real.foot_forces):  # the sensed forces: the swing
        builder.Connect(estimator.GetOutputPort("foot_forces"), port) if port else None  # legs', the EKF's
    if config.adapt:  # the learnt soil feeds the leg MPC (else it is only reported)
        builder.Connect(estimator.GetOutputPort("soil_estimate"), leg.GetInputPort("soil_estimate"))
    builder.ExportInput(station.GetInputPort("applied_spatial_force"), "applied_spatial_force")
    builder.ExportOutput(state, "robot_state")
    builder.ExportOutput(station.GetOutputPort("contact_state"), "contact_state")
    builder.ExportOutput(swing.GetOutputPort("contact"), "contact")
    if real is not None and real.estimated is not None:
        logged["estimated_state"] = real.estimated
    loggers = AddLoggers(builder, {"state": state, "contact_state": station.GetOutputPort("contact_state"),
                                   "contact": swing.GetOutputPort("contact"), **logged}, LOG_PERIOD,
                         {"leg_status": leg.GetOutputPort("status"), "arm_status": arm.GetOutputPort("status")},
                         h.period)
    diagram = builder.Build()
    diagram.set_name("walking_loop")
    return diagram, info, loggers, schedule


FALL_HEIGHT = 0.45  # m: a trunk centre below this has fallen (walking height 0.735 m)
FALL_TILT_DEG = 30.0  # deg
SUCCESS_TILT_DEG = 10.0  # deg (the bar)
SUCCESS_SPEED_ERROR = 0.10  # relative


@dataclasses.dataclass
class WalkResult:
    terrain: str
    gait: str
    command: dict  # speed, lateral (m/s), yaw_rate (rad/s)
    distance_travelled: float  # m, the trunk's horizontal displacement, start to end (straight line)
    # m/s along the path (averaged over each gait period) over the steady part; a walk too short for
    # one: the command's speed times the distance travelled over the distance commanded
    mean_speed: float
    speed_error: float  # relative, mean_speed vs the commanded speed
    velocity_rms_error: float  # m/s, rms of the trunk's horizontal velocity minus the command's, per sample
    speed_window: str  # "steady" (the command's plateau, 0.5 s after its ramp) or "whole" (a walk too short for one)
    heading_error_deg: float  # the heading's drift from the commanded one at the end
    trunk_height_rms_error: float  # m, vs the starting height, over the steady part (or the whole walk)
    trunk_tilt_max_deg: float
    foot_slip_max: float  # m per stance
    sinkage_max: float  # m
    touchdown_timing_error_ms: dict  # p50, p99 of |actual - planned|
    ee_frame: str  # where the gripper was held: "trunk" (carry) or "world" (hold while walking)
    ee_deviation_max: float  # m, the gripper's distance from the point it is held at, in ee_frame, while walking
    ee_deviation_rms: float  # m
    ee_orientation_deviation_max_deg: float  # the gripper's largest rotation, in ee_frame
    fell: bool
    mpc_solve_ms_p50: float  # the leg MPC
    mpc_solve_ms_p99: float
    mpc_solve_ms: dict  # per MPC ("leg", "arm"): {p50, p99, max} of the solve's wall time (ms)
    deadline_misses: dict  # per MPC: ticks whose solve took longer than the tick (20 ms)
    realtime_factor: float
    sim_step: float  # s
    duration: float  # s simulated
    success: bool
    failure: Optional[str] = None
    robot: str = DEFAULT_ROBOT  # the robot spec (a built-in name or a spec file)
    # On a ground map, the trunk's height (its rms error) and tilt are taken from the ground plane
    # under the feet (analysis/outcome/ground_metrics.py); `regions`: the figures per soil region
    # crossed (the terrain's, each patch's), None on a scene of one soil.
    regions: Optional[list] = None
    adapt: bool = True  # the leg MPC took the soil estimate (scenario.controller.adapt)
    # The soil learnt under each foot and its error against the truth (analysis/outcome/
    # soil_estimate_metrics.py; on a ground map also per region and the re-convergence times).
    soil_estimate: Optional[dict] = None
    target_rpy: Optional[list] = None  # deg, the gripper's orientation held (None: its point alone)

    def to_json(self) -> dict:
        return dataclasses.asdict(self)


def SimulateWalk(diagram, loggers, duration: float, height_map=None, fall_height: float = FALL_HEIGHT):
    """Advances a walking loop `duration` s in 0.25 s pieces, stopping at a fall (trunk below
    `fall_height`, scenario.robot.RobotFallHeight, or tilted past FALL_TILT_DEG, from the ground
    plane under it on a `height_map`) or a simulation error. Returns (plant, root context, logs {name: VectorLog},
    failure (None or one line), wall-clock s)."""
    from locosoil.analysis.outcome.ground_metrics import ground_under_trunk, tilt_from_ground
    sim = Simulator(diagram)
    plant = diagram.GetSubsystemByName("station").GetSubsystemByName("plant")
    failure, t = None, 0.0
    hips = list(NominalFeet(plant))  # the hips' x, y (the legs hanging straight; the paper robot's hips)
    wall0 = time.perf_counter()
    with OneBlasThread():
        while t < duration - 1e-12 and failure is None:
            t = min(t + 0.25, duration)
            try:
                sim.AdvanceTo(t)
            except RuntimeError as e:
                failure = f"simulation error at t = {sim.get_context().get_time():.3f} s: {str(e).splitlines()[0]}"
                break
            x = np.asarray(plant.GetPositions(plant.GetMyContextFromRoot(sim.get_context())))
            if not np.all(np.isfinite(x)):
                failure = f"fell at t = {t:.2f} s (the state diverged)"
                break
            z0, normal = ground_under_trunk(height_map, x[:, None], hips)
            tilt = np.degrees(float(tilt_from_ground(x[0:4, None], normal)[0]))
            if x[6] - z0[0] < fall_height or tilt > FALL_TILT_DEG:
                failure = f"fell at t = {t:.2f} s (trunk height {x[6] - z0[0]:.3f} m, tilt {tilt:.1f} deg)"
    wall = time.perf_counter() - wall0
    root = sim.get_context()
    return plant, root, {k: v.FindLog(root) for k, v in loggers.items()}, failure, wall


def RunWalk(scenario: Scenario, walk: WalkSettings) -> tuple:
    """Simulates scenario.duration s of the walk; returns (WalkResult, logs dict)."""
    from locosoil.analysis.outcome import ground_metrics as gm
    from locosoil.analysis.outcome import soil_estimate_metrics as sem
    from locosoil.analysis.outcome import walking_metrics as wm

    diagram, info, loggers, schedule = MakeWalkingLoop(scenario, walk)
    true_map = info.ground.height_map if info.ground is not None else None
    plant, root, logs, failure, wall = SimulateWalk(diagram, loggers, scenario.duration, true_map,
                                                    RobotFallHeight(ScenarioRobot(scenario), FALL_HEIGHT))
    times, state = logs["state"].sample_times(), logs["state"].data()
    contact, cs = logs["contact"].data(), logs["contact_state"].data()
    cmd = walk.command
    steady0 = walk.gait.start_time + cmd.accel_time + 0.5
    steady1 = min(times[-1], cmd.stop_time)
    fell = failure is not None
    from locosoil.systems.locomotion.walking_leg_mpc import body_velocity, commanded_velocity

    start = walk.gait.start_time
    yaw = wm.heading(state)
    # A route (segments: a fetch's turn and walk, a course's legs) has no one speed: its legs are judged
    # by their caller (experiments/courses.py), its regions below against the command per sample.
    commanded = float(np.hypot(cmd.speed, cmd.lateral))
    steady = steady1 - steady0 > 0.5
    if steady:  # the command's plateau
        mean_speed = wm.mean_path_speed(times, state, steady0, steady1, schedule.period)
        window = (steady0, steady1)
    else:  # too short for a plateau: judged over the whole walk, its distance against the command's
        window = (start, min(times[-1], cmd.stop_time + cmd.accel_time))
        asked = wm.commanded_distance(times, lambda ti: float(np.hypot(*body_velocity(cmd, start, ti)[:2])))
        travelled = float(np.hypot(state[4, -1] - state[4, 0], state[5, -1] - state[5, 0]))
        mean_speed = commanded * travelled / asked if asked > 0 else float("nan")
    m = (times >= window[0]) & (times <= window[1])
    ground_z, normals = gm.ground_under_trunk(true_map, state, list(NominalFeet(plant)))
    above = state[6] - ground_z  # m, the trunk above the ground plane under it (z on flat ground)
    height_rms = float(np.sqrt(np.mean((above[m] - above[0]) ** 2))) if np.any(m) else float("nan")
    velocity_rms = wm.velocity_rms_error(times, state, plant.num_positions(),
                                         lambda ti, y: commanded_velocity(cmd, start, ti, y)[0], *window)
    wz = np.array([body_velocity(cmd, start, ti)[2] for ti in times])
    expected_yaw = yaw[0] + float(np.sum(0.5 * (wz[1:] + wz[:-1]) * np.diff(times)))  # rad, the commanded turn
    heading_err = float(np.degrees(np.angle(np.exp(1j * (yaw[-1] - expected_yaw)))))
    speed_error = (mean_speed - commanded) / commanded if commanded > 0 else float("nan")
    tilt = float(np.degrees(gm.tilt_from_ground(state[0:4], normals)).max())
    td = np.abs(wm.touchdown_errors(times, contact, schedule)) * 1e3
    solve = {k: metrics.solve_time_figures(logs[f"{k}_status"].sample_times(), logs[f"{k}_status"].data(),
                                           scenario.controller.leg.horizon.period) for k in ("leg", "arm")}
    if failure is None and tilt > SUCCESS_TILT_DEG:
        failure = f"tilted {tilt:.1f} deg, beyond {SUCCESS_TILT_DEG:g} deg"
    elif failure is None and commanded > 0 and not (np.isfinite(speed_error) and abs(speed_error) <= SUCCESS_SPEED_ERROR):
        failure = f"speed error {100 * speed_error:+.1f} %, beyond +-{100 * SUCCESS_SPEED_ERROR:g} %"
    success = failure is None
    # The gripper over the walk (from the gait's start: an unknown payload's first sag, while
    # standing, is the reach's business).
    R_ref = None  # the held orientation (target_rpy's: in world, or in the trunk frame as MakeWalkingLoop's R_BT)
    if scenario.target_rpy is not None and walk.reach is None:
        R_WB0 = floating_body(plant).EvalPoseInWorld(plant.CreateDefaultContext()).rotation().matrix()
        R_ref = ScenarioOrientation(scenario, check=False)
        R_ref = R_ref if walk.hold == "world" else R_WB0.T @ R_ref
    ee_max, ee_rms, ee_rot = wm.end_effector_deviation(plant, state, walk.hold, times >= walk.gait.start_time, R_ref)
    result = WalkResult(
        terrain=info.soil.name, gait=walk.gait.gait,
        command={"speed": cmd.speed, "lateral": cmd.lateral, "yaw_rate": cmd.yaw_rate},
        distance_travelled=float(np.hypot(state[4, -1] - state[4, 0], state[5, -1] - state[5, 0])),
        mean_speed=mean_speed, speed_error=float(speed_error), velocity_rms_error=velocity_rms,
        speed_window="steady" if steady else "whole", heading_error_deg=heading_err,
        trunk_height_rms_error=height_rms, trunk_tilt_max_deg=tilt,
        foot_slip_max=wm.foot_slip_per_stance(times, contact, cs), sinkage_max=metrics.max_over_legs(cs, "d"),
        touchdown_timing_error_ms={"p50": metrics.percentile(td, 50), "p99": metrics.percentile(td, 99)},
        ee_frame=walk.hold, ee_deviation_max=ee_max, ee_deviation_rms=ee_rms, ee_orientation_deviation_max_deg=ee_rot,
        fell=fell, mpc_solve_ms_p50=solve["leg"][0]["p50"], mpc_solve_ms_p99=solve["leg"][0]["p99"],
        mpc_solve_ms={k: v[0] for k, v in solve.items()}, deadline_misses={k: v[1] for k, v in solve.items()},
        realtime_factor=float(times[-1] / wall) if wall > 0 else float("inf"), sim_step=info.time_step,
        duration=float(times[-1]), success=success, failure=failure, robot=scenario.robot,
        target_rpy=scenario.target_rpy)
    if info.ground is not None:
        asked = np.array([float(np.hypot(*body_velocity(cmd, start, ti)[:2])) for ti in times])
        result.regions = gm.patch_figures(times, state, contact, cs, info.ground.patches.index,
                                          [info.soil.name, *(s.name for s in info.ground.soils)], asked)
    result.adapt = scenario.controller.adapt
    truths = sem.StationTruths(info, plant)
    result.soil_estimate = sem.walk_summary(times, contact, logs["soil_estimate"].data(), cs, truths,
                                            info.ground.patches.index if info.ground is not None else None)
    return result, {"plant": plant, "times": times, "state": state, "contact": contact, "contact_state": cs, "schedule": schedule,
                    "soil_estimate": logs["soil_estimate"].data(), "soil_truths": truths,
                    "estimated_state": logs["estimated_state"].data() if "estimated_state" in logs else None,
                    "footprints": gm.footprints(diagram, root), "foot_radius": gm.foot_radius(info),
                    "ground": info.ground, "robot": ScenarioRobot(scenario)}


MAX_SPEED = {"trot": 1.0, "pace": 0.5, "walk": 0.3, "stand": 0.0}  # m/s a gait is offered for (walk: static)


def WalkPlan(gait: str, speed: float, lateral: float = 0.0, yaw_rate: float = 0.0, distance: float = None,
             duration: float = None, start_time: float = 0.5, accel_time: float = 1.0, settle: float = 1.0,
             hold: str = "trunk"):
    """(WalkSettings, duration): start standing, accelerate over `accel_time`, walk `distance` m
    (or until `duration` s), decelerate, stop the gait and settle. ValueError on a bad field."""
    from locosoil.models.errors import ParameterError

    if gait not in MAX_SPEED:
        raise ParameterError(f"--gait {gait!r} is unknown: allowed {', '.join(MAX_SPEED)}")
    v = float(np.hypot(speed, lateral))
    if not (np.isfinite(v) and v <= MAX_SPEED[gait] + 1e-12):
        raise ParameterError(f"--speed/--lateral = {v:g} m/s is out of range for {gait}: allowed 0 to "
                             f"{MAX_SPEED[gait]:g} m/s")
    if not (np.isfinite(yaw_rate) and abs(yaw_rate) <= 1.0):
        raise ParameterError(f"--yaw-rate = {yaw_rate!r} is out of range: allowed -1 to 1 rad/s")
    if distance is not None:
        if not (np.isfinite(distance) and distance > 0.0):
            raise ParameterError(f"--distance = {distance!r} is out of range: allowed a finite value > 0 (m)")
        if v <= 0.0:
            raise ParameterError("--distance needs a speed > 0 (m/s)")
        stop = start_time + max(distance / v, accel_time)  # the ramps up and down add half a ramp each
    else:
        if duration is None or not (np.isfinite(duration) and duration > 0.0):
            raise ParameterError(f"--duration = {duration!r} is out of range: allowed a finite value > 0 (s)")
        stop = math.inf
    command = WalkCommand(speed=speed, lateral=lateral, yaw_rate=yaw_rate, accel_time=accel_time, stop_time=stop)
    gait_stop = stop + accel_time if math.isfinite(stop) else math.inf
    if hold not in ("trunk", "world"):
        raise ParameterError(f"--hold-ee {hold!r} is unknown: allowed trunk, world")
    walk = WalkSettings(gait=GaitParams(gait=gait, start_time=start_time, stop_time=gait_stop), command=command,
                        hold=hold)
    total = duration if distance is None else gait_stop + settle
    return walk, float(total)
