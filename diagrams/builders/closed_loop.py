"""The closed loop: station + leg-force MPC + arm-motion MPC + whole-body command + loggers.

`MakeClosedLoop(scenario)` wires it as a Diagram with exported ports (README, "Ports");
`FixScenarioInputs(diagram, context, scenario)` gives its `target` input the scenario's target;
`RunReach(scenario)` simulates one reach case and returns a ReachResult whose `to_json()` has the
fields of one case's outcome (README, "Outcome fields").
"""

import dataclasses
import time
from typing import Optional

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from locosoil.models.robots.spec import DEFAULT_ROBOT
from locosoil.diagrams.builders.blas_threads import OneBlasThread
from locosoil.analysis.outcome import metrics
from locosoil.diagrams.scenario.robot import (ControllerModelError, RefuseForSpecRobot, RobotArm, RobotConfig,
                                              RobotDefaultTarget, RobotFallHeight, ScenarioRobot, check_reachable)
from locosoil.diagrams.scenario.schema import Scenario
from locosoil.diagrams.builders.realistic_robot import (AddRealism, ControllerGeometry, ControllerRobot, ControllerSoil,
                                                        ControllerTerrain, MakeControllerPlant, MpcOutput)
from locosoil.diagrams.builders.station import GRAVITY, AddLoggers, MakeStation, StationInfo
from locosoil.models.robots.robot import LEG_NAMES
from locosoil.systems.multibody.serial_leg import RobotLegs
from locosoil.models.errors import ParameterError
from locosoil.systems.control.arm_motion_mpc import ArmMotionMpc
from locosoil.systems.scene.end_effector_position import EndEffectorPosition
from locosoil.systems.control.leg_force_mpc import LegForceMpc
from locosoil.systems.sensing.state_noise import StateNoise
from locosoil.systems.control.whole_body_command import SaturationCounter, WholeBodyCommandGains

DEFAULT_TARGET = (1.0506, 0.2062, 1.2662)  # m, the paper's sand target 1 (Table III)
STEADY_WINDOW = 0.5  # s, the steady-state error is the mean over the last 0.5 s
SETTLE_TOLERANCE = 5e-3  # m
SUCCESS_ERROR = 5e-3  # m per axis
SUCCESS_TILT_DEG = 5.0  # deg
LOG_PERIOD = 0.005  # s
FALL_HEIGHT = 0.2  # m: a trunk centre below this is on the ground (standing: 0.735 m)


def MakeClosedLoop(scenario: Scenario, meshcat=None):
    """Wires the whole-body closed loop for `scenario` (its soil, disturbances and `controller`
    settings).

    Ports of the returned Diagram "closed_loop":
    - inputs `target` (3, m, world: the end effector's target; FixValue it, or connect a
      source; `FixScenarioInputs` fixes the scenario's), with scenario.target_rpy also
      `target_orientation` (4, the quaternion wxyz of R_WT), `applied_spatial_force` (a list of
      ExternallyAppliedSpatialForce: extra disturbances on the robot; optional);
    - outputs `robot_state` ([q; v], 49), `end_effector_position` (3, m, world),
      `contact_state` (32; locosoil.systems.soil.contact_state reads it by leg and field),
      `leg_mpc_status`, `arm_mpc_status` ([solver status, solve time (ms), linearizations]),
      `actuation` (18, N m), `foot_forces` (12, N, the leg MPC's commanded forces), `ee_force`
      (3, N; with target_rpy 6, the force and the moment, N and N m), `body_poses` (the plant's).

    Returns:
        (diagram, info, loggers): loggers by name: "state", "end_effector_position",
        "contact_state", "actuation" (every 5 ms); "leg_status", "arm_status", "foot_forces",
        "ee_force", "saturation_count" (every controller period).
    """
    robot = ScenarioRobot(scenario)
    config = RobotConfig(scenario, robot)
    builder = DiagramBuilder()
    if robot is not None:
        RefuseForSpecRobot(scenario, robot)
    station, info = MakeStation(scenario, meshcat=meshcat, allow_height_map=True, robot=robot)
    terrain = ControllerTerrain(scenario, info)  # the ground's shape the controllers see (None: flat)
    builder.AddSystem(station)
    plant, radii, mass = ControllerRobot(scenario, robot)
    model_soil = ControllerSoil(scenario)
    ref_depth = model_soil.static_sinkage(mass * GRAVITY / 4)
    leg = builder.AddSystem(LegForceMpc(plant, config.leg, model_soil, ref_depth, terrain, radii))
    leg.set_name("leg_force_mpc")
    pose = scenario.target_rpy is not None  # the gripper's whole pose (ArmMotionMpc's `pose`)
    damping = WholeBodyCommandGains.Of(plant, config.command, wrist_pd=False).ArmDamping(plant) if pose else None
    arm = builder.AddSystem(ArmMotionMpc(plant, config.arm, pose=pose, joint_damping=damping))
    arm.set_name("arm_motion_mpc")
    for mpc in (leg, arm):
        mpc.SetFailureWindow(scenario.faults.mpc_failure)
    cmd = AddWholeBodyCommand(builder, plant, config.command, wrist_pd=not pose)
    ee = builder.AddSystem(EndEffectorPosition(station.GetSubsystemByName("plant")))
    ee.set_name("end_effector_position")
    state = station.GetOutputPort("state")
    builder.Connect(state, ee.GetInputPort("state"))
    measured = state  # what the controllers read
    noise = scenario.state_noise
    if noise.position > 0.0 or noise.velocity > 0.0:
        sensor = builder.AddSystem(StateNoise(plant, noise.position, noise.velocity, scenario.random_seed,
                                              info.time_step))
        sensor.set_name("state_noise")
        builder.Connect(state, sensor.GetInputPort("state"))
        measured = sensor.GetOutputPort("noisy_state")
    real = None
    if not scenario.realism.is_ideal():
        if measured is not state:
            raise ParameterError("state_noise and a realism other than ideal are alternatives: allowed one of them")
        real = AddRealism(builder, station, info, scenario, plant, terrain=terrain,
                          legs=None if robot is None else RobotLegs(plant, radii))
    if real is not None:
        measured = real.measured
    for port in (leg.GetInputPort("state"), arm.GetInputPort("state"), cmd.GetInputPort("state")):
        builder.Connect(measured, port)
    if real is not None and real.arm_target is not None:  # the camera closes the arm's loop
        builder.ExportInput(real.target_inputs[0], "target")
        for port in real.target_inputs[1:]:
            builder.ConnectInput("target", port)
        builder.Connect(real.arm_target, arm.GetInputPort("target"))
    else:
        builder.ExportInput(arm.GetInputPort("target"), "target")
    if pose:
        builder.ExportInput(arm.GetInputPort("target_orientation"), "target_orientation")
    builder.ExportInput(station.GetInputPort("applied_spatial_force"), "applied_spatial_force")
    builder.Connect(MpcOutput(builder, scenario, leg, "leg_torque", info.time_step), cmd.GetInputPort("leg_torque"))
    builder.Connect(MpcOutput(builder, scenario, arm, "arm_torque", info.time_step), cmd.GetInputPort("arm_torque"))
    builder.Connect(cmd.GetOutputPort("actuation"), real.actuation if real is not None else station.GetInputPort("actuation"))
    for name, port in (("robot_state", state), ("end_effector_position", ee.get_output_port()),
                       ("contact_state", station.GetOutputPort("contact_state")),
                       ("leg_mpc_status", leg.GetOutputPort("status")), ("arm_mpc_status", arm.GetOutputPort("status")),
                       ("actuation", cmd.GetOutputPort("actuation")), ("foot_forces", leg.GetOutputPort("foot_forces")),
                       ("ee_force", arm.GetOutputPort("ee_force")), ("body_poses", station.GetOutputPort("body_poses"))):
        builder.ExportOutput(port, name)
    period = config.leg.horizon.period
    loggers = AddLoggers(
        builder,
        {"state": state, "end_effector_position": ee.get_output_port(),
         "contact_state": station.GetOutputPort("contact_state"), "actuation": cmd.GetOutputPort("actuation"),
         **({"estimated_state": real.estimated} if real is not None and real.estimated is not None else {})},
        LOG_PERIOD,
        {"leg_status": leg.GetOutputPort("status"), "arm_status": arm.GetOutputPort("status"),
         "foot_forces": leg.GetOutputPort("foot_forces"), "ee_force": arm.GetOutputPort("ee_force"),
         "saturation_count": cmd.GetOutputPort("saturation_count")},
        period,
    )
    diagram = builder.Build()
    diagram.set_name("closed_loop")
    return diagram, info, loggers


def AddWholeBodyCommand(builder, plant, params, wrist_pd: bool = True):
    """The whole-body command (systems.control.whole_body_command's law) from Drake's systems, so that
    nothing of it runs in Python per plant step: [tau_leg; tau_arm] (Multiplexer) + K x + k0
    (MatrixGain, ConstantVectorSource, Adder), clipped (Saturation); the SaturationCounter reads
    the unclipped sum every controller period. Returns the Diagram "whole_body_command": inputs
    `state`, `leg_torque` (12), `arm_torque` (6); outputs `actuation` (18, N m),
    `saturation_count` (1). wrist_pd False: the wrist only damped (the arm MPC turns the gripper)."""
    from pydrake.systems.primitives import Adder, ConstantVectorSource, MatrixGain, Multiplexer, Saturation

    gains = WholeBodyCommandGains.Of(plant, params, wrist_pd)
    na = len(gains.k0)
    sub = DiagramBuilder()
    mux = sub.AddNamedSystem("mpc_torques", Multiplexer([12, na - 12]))
    feedback = sub.AddNamedSystem("damping_and_wrist_pd", MatrixGain(gains.K))
    offset = sub.AddNamedSystem("wrist_setpoint", ConstantVectorSource(gains.k0))
    add = sub.AddNamedSystem("sum", Adder(3, na))
    clip = sub.AddNamedSystem("torque_limits", Saturation(-gains.limit, gains.limit))
    count = sub.AddNamedSystem("saturation_counter", SaturationCounter(gains.limit, params.period))
    sub.Connect(mux.get_output_port(), add.get_input_port(0))
    sub.Connect(feedback.get_output_port(), add.get_input_port(1))
    sub.Connect(offset.get_output_port(), add.get_input_port(2))
    sub.Connect(add.get_output_port(), clip.get_input_port())
    sub.Connect(add.get_output_port(), count.GetInputPort("raw_actuation"))
    sub.ExportInput(feedback.get_input_port(), "state")
    sub.ExportInput(mux.get_input_port(0), "leg_torque")
    sub.ExportInput(mux.get_input_port(1), "arm_torque")
    sub.ExportOutput(clip.get_output_port(), "actuation")
    sub.ExportOutput(count.GetOutputPort("saturation_count"), "saturation_count")
    diagram = sub.Build()
    diagram.set_name("whole_body_command")
    return builder.AddSystem(diagram)


def ScenarioTarget(scenario: Scenario) -> np.ndarray:
    """The scenario's end-effector target (m, world; the paper's sand target 1 when unset, or that
    target moved into another robot's workspace), checked reachable by the robot's own model
    (ControllerGeometry: perturbed under model error; a robot spec's inverse kinematics;
    ParameterError otherwise)."""
    robot = ScenarioRobot(scenario)
    if robot is not None:
        target = np.asarray(scenario.target if scenario.target is not None else RobotDefaultTarget(robot, DEFAULT_TARGET),
                            float)
        RobotArm(robot, ControllerModelError(scenario)).check_reachable(target)  # the controllers' own model
        return target
    target = np.asarray(scenario.target if scenario.target is not None else DEFAULT_TARGET, float)
    check_reachable(target, ControllerGeometry(scenario))
    return target


def ScenarioOrientation(scenario: Scenario, check: bool = True, target=None):
    """R_WT (3 x 3) of the scenario's target_rpy (deg, Drake's RollPitchYaw), or None (the point
    alone); `check`: the pose reachable at the scenario's target (`target`, ScenarioTarget's when
    None), by the inverse kinematics of the robot's spec (the paper robot's own,
    models/robots/paper.yaml; ParameterError otherwise)."""
    if scenario.target_rpy is None:
        return None
    from pydrake.math import RollPitchYaw

    R_WT = RollPitchYaw(np.radians(scenario.target_rpy)).ToRotationMatrix().matrix()
    if check:
        from locosoil.models.robots.spec import LoadRobotSpec

        robot = ScenarioRobot(scenario)
        arm = RobotArm(robot, ControllerModelError(scenario)) if robot is not None else RobotArm(LoadRobotSpec(DEFAULT_ROBOT))
        arm.check_reachable(ScenarioTarget(scenario) if target is None else target, R_WT=R_WT,
                            rpy_deg=scenario.target_rpy)
    return R_WT


def FixScenarioInputs(diagram, context, scenario: Scenario):
    """Fixes the closed loop's `target` input in `context` (the root Context) to the scenario's
    target (ScenarioTarget), and `target_orientation` to its target_rpy's (ScenarioOrientation).
    `applied_spatial_force` stays free: unconnected, it adds nothing."""
    target = ScenarioTarget(scenario)  # checked reachable once (a spec robot's by its inverse kinematics)
    diagram.GetInputPort("target").FixValue(context, target)
    R_WT = ScenarioOrientation(scenario, target=target)
    if R_WT is not None:
        from pydrake.math import RotationMatrix

        diagram.GetInputPort("target_orientation").FixValue(context, RotationMatrix(R_WT).ToQuaternion().wxyz())


@dataclasses.dataclass
class ReachLogs:
    """What a reach run logged (numpy arrays; columns are samples)."""

    times: np.ndarray
    state: np.ndarray
    ee: np.ndarray
    contact_state: np.ndarray
    actuation: np.ndarray
    mpc_times: np.ndarray
    leg_status: np.ndarray
    arm_status: np.ndarray
    foot_forces: np.ndarray
    saturation_count: float
    controller_period: float = 0.02  # s, the MPCs' tick
    estimated_state: Optional[np.ndarray] = None  # what the controllers read (a realism's estimator), or None
    ee_rotation_error: Optional[np.ndarray] = None  # rad per sample, R_WE against the target_rpy's R_WT (None: none)


@dataclasses.dataclass
class ReachResult:
    terrain: str
    target: list
    ee_final: list
    error_abs: list  # m per axis, mean over the last 0.5 s vs the target
    error_norm: float  # m
    settle_time: float  # s; inf when never within 5 mm
    trunk_tilt_max_deg: float
    trunk_height_change: float  # m, final minus initial trunk height
    foot_slip_max: float  # m
    sinkage_max: float  # m
    mpc_solve_ms_p50: float  # the leg MPC (the larger problem)
    mpc_solve_ms_p99: float
    arm_mpc_solve_ms_p50: float
    arm_mpc_solve_ms_p99: float
    mpc_solve_ms: dict  # per MPC ("leg", "arm"): {p50, p99, max} of the solve's wall time (ms)
    deadline_misses: dict  # per MPC: ticks whose solve took longer than the tick (20 ms)
    mpc_fallbacks: int  # solves that took the fallback, both MPCs
    first_fallback_time: Optional[float]  # s, the first tick that took it (None: none did)
    saturation_ticks: int  # controller ticks with an actuator at its limit
    realtime_factor: float
    sim_step: float  # s
    duration: float  # s
    success: bool
    failure: Optional[str] = None  # why the run stopped early, if it did
    robot: str = DEFAULT_ROBOT  # the robot spec (a built-in name or a spec file)
    target_rpy: Optional[list] = None  # deg, the gripper's target orientation (None: the point alone)
    orientation_error_deg: Optional[float] = None  # deg, the angle from it, mean over the last 0.5 s

    def to_json(self) -> dict:
        d = dataclasses.asdict(self)
        d["settle_time"] = None if not np.isfinite(self.settle_time) else self.settle_time
        return d


def SimulateReach(scenario: Scenario, meshcat=None):
    """Runs the closed loop; returns (logs, info, wall time (s), failure or None, diagram). With
    scenario.visualize and a `meshcat`, it paces the run at scenario.realtime_rate."""
    diagram, info, loggers = MakeClosedLoop(scenario, meshcat)
    simulator = Simulator(diagram)
    FixScenarioInputs(diagram, simulator.get_mutable_context(), scenario)
    if scenario.visualize and meshcat is not None:
        simulator.set_target_realtime_rate(scenario.realtime_rate)
    t0 = time.perf_counter()  # from Initialize: a paced run's clock starts there
    with OneBlasThread():
        simulator.Initialize()
        plant = diagram.GetSubsystemByName("station").GetSubsystemByName("plant")
        failure = None
        # Advance in chunks to stop a diverging run early, keeping the partial log.
        t, chunk = 0.0, 0.25
        root = simulator.get_context()
        fall_height = RobotFallHeight(ScenarioRobot(scenario), FALL_HEIGHT)
        while t < scenario.duration - 1e-12:
            t_next = min(t + chunk, scenario.duration)
            try:
                simulator.AdvanceTo(t_next)
            except RuntimeError as e:  # e.g. the contact solver failing on a diverged state
                failure = f"simulation error at t = {root.get_time():.4f} s: {str(e).splitlines()[0]}"
                break
            t = t_next
            x = plant.GetPositions(plant.GetMyContextFromRoot(root))
            if not np.all(np.isfinite(x)):
                failure = f"non-finite state at t = {_first_bad_time(loggers['state'].FindLog(root)):.4f} s"
                break
            if x[6] < fall_height:
                log = loggers["state"].FindLog(root)
                low = np.nonzero(log.data()[6] < fall_height)[0]
                t_fall = float(log.sample_times()[low[0]]) if len(low) else t
                failure = f"trunk on the ground (height < {fall_height:.3g} m) at t = {t_fall:.3f} s"
                break
    wall = time.perf_counter() - t0
    log = {k: v.FindLog(root) for k, v in loggers.items()}
    xs = log["state"]
    states = xs.data()
    logs = ReachLogs(
        times=xs.sample_times(), state=states, ee=metrics.end_effector_positions(plant, np.nan_to_num(states)),
        contact_state=log["contact_state"].data(), actuation=log["actuation"].data(),
        mpc_times=log["leg_status"].sample_times(), leg_status=log["leg_status"].data(),
        arm_status=log["arm_status"].data(), foot_forces=log["foot_forces"].data(),
        saturation_count=float(log["saturation_count"].data()[0, -1]) if log["saturation_count"].num_samples() else 0.0,
        controller_period=scenario.controller.leg.horizon.period,
        estimated_state=log["estimated_state"].data() if "estimated_state" in log else None,
    )
    R_WT = ScenarioOrientation(scenario, check=False)
    if R_WT is not None:
        logs.ee_rotation_error = metrics.end_effector_rotation_errors(plant, np.nan_to_num(states), R_WT)
    return logs, info, wall, failure, diagram


def _first_bad_time(log) -> float:
    """The first logged time whose state is not finite (the chunk's end if none is logged)."""
    bad = np.nonzero(~np.all(np.isfinite(log.data()), axis=0))[0]
    return float(log.sample_times()[bad[0]]) if len(bad) else float("nan")


def SummarizeReach(scenario: Scenario, info: StationInfo, logs: ReachLogs, wall: float, failure=None):
    """The ReachResult of a run's logs (pure)."""
    target = ScenarioTarget(scenario)
    t = logs.times
    err = metrics.steady_state_error(t, logs.ee, target, STEADY_WINDOW)
    ee_final = metrics.window_mean(t, logs.ee, STEADY_WINDOW)
    if info.ground is not None and info.ground.height_map is not None:  # from the ground plane under the trunk
        from locosoil.analysis.outcome.ground_metrics import ground_under_trunk, tilt_from_ground
        from locosoil.systems.multibody.leg_kinematics import LegChain

        plant = MakeControllerPlant()
        hips = [LegChain(plant, leg).p_BH[0:2] for leg in LEG_NAMES]
        _, normals = ground_under_trunk(info.ground.height_map, logs.state, hips)
        tilt = np.degrees(tilt_from_ground(logs.state[0:4], normals)).max()
    else:
        tilt = np.degrees(metrics.trunk_tilt(logs.state[0:4])).max()
    height = logs.state[6]
    slip = max(float(metrics.foot_slip(logs.contact_state, leg).max()) for leg in LEG_NAMES)
    sink = metrics.max_over_legs(logs.contact_state, "d")
    failed = (logs.leg_status[0] != 0) | (logs.arm_status[0] != 0)
    fallbacks = int(np.sum(logs.leg_status[0] != 0) + np.sum(logs.arm_status[0] != 0))
    # A status sample at t holds the result of the tick at t - T (discrete outputs are logged
    # before the update of the same instant).
    period = logs.controller_period
    solve = {k: metrics.solve_time_figures(logs.mpc_times, s, period)
             for k, s in (("leg", logs.leg_status), ("arm", logs.arm_status))}
    first_fallback = float(logs.mpc_times[np.argmax(failed)] - period) if np.any(failed) else None
    simulated = float(t[-1]) if len(t) else 0.0
    success = bool(failure is None and np.all(err <= SUCCESS_ERROR) and tilt <= SUCCESS_TILT_DEG)
    return ReachResult(
        terrain=info.soil.name, target=target.tolist(), ee_final=ee_final.tolist(), error_abs=err.tolist(),
        error_norm=float(np.linalg.norm(err)),
        settle_time=metrics.settle_time(t, logs.ee, target, SETTLE_TOLERANCE),
        trunk_tilt_max_deg=float(tilt), trunk_height_change=float(height[-1] - height[0]),
        foot_slip_max=slip, sinkage_max=sink,
        mpc_solve_ms_p50=solve["leg"][0]["p50"], mpc_solve_ms_p99=solve["leg"][0]["p99"],
        arm_mpc_solve_ms_p50=solve["arm"][0]["p50"], arm_mpc_solve_ms_p99=solve["arm"][0]["p99"],
        mpc_solve_ms={k: v[0] for k, v in solve.items()}, deadline_misses={k: v[1] for k, v in solve.items()},
        mpc_fallbacks=fallbacks, first_fallback_time=first_fallback, saturation_ticks=int(logs.saturation_count),
        realtime_factor=simulated / wall if wall > 0 else float("inf"), sim_step=info.time_step,
        duration=simulated, success=success, failure=failure, robot=scenario.robot, target_rpy=scenario.target_rpy,
        orientation_error_deg=None if logs.ee_rotation_error is None else float(np.degrees(
            metrics.window_mean(t, logs.ee_rotation_error[None, :], STEADY_WINDOW)[0])),
    )


def RunReach(scenario: Scenario, meshcat=None):
    """Simulates one reach case. Returns (ReachResult, ReachLogs)."""
    logs, info, wall, failure, _ = SimulateReach(scenario, meshcat)
    return SummarizeReach(scenario, info, logs, wall, failure), logs
