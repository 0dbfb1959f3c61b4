"""The standing baseline: station + JointPdController holding the standing pose, with loggers.

`RunStand(scenario)` simulates it and returns a StandResult: per foot the static sinkage
measured and the analytic one (the foot's load / K_N, n = 1; (load / K_N)^(1/n) otherwise, with
the load taken from the simulation's own equilibrium), trunk height and tilt, the step used and
the real-time factor.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from locosoil.diagrams.builders.blas_threads import OneBlasThread
from locosoil.analysis.outcome import metrics
from locosoil.analysis.outcome.ground_metrics import tilt_from_ground
from locosoil.diagrams.scenario.schema import Scenario
from locosoil.diagrams.builders.station import AddLoggers, MakeStation, StationInfo
from locosoil.models.errors import ParameterError
from locosoil.models.robots.loader import FootPoints, RobotModelIn, RobotScales
from locosoil.models.robots.robot import ACTUATED_JOINTS, LEG_NAMES, ArmInverseKinematics, RobotGeometry
from locosoil.models.robots.spec import DEFAULT_ROBOT, LoadRobotSpec
from locosoil.systems.soil.contact_state import contact_field, foot_force, foot_position
from locosoil.systems.control.joint_pd_controller import JointPdController, JointPdParams, RobotPdGains, StaticBalance

SETTLE_WINDOW = 0.2  # s, window of the final means
MAX_TILT_DEG = 10.0  # deg, a stand that tilts more has failed


def BuildStandingLoop(scenario: Scenario, params: JointPdParams = None, meshcat=None):
    """Station + PD baseline + loggers. The PD holds the standing pose (the arm at the
    scenario's target by IK, when one is set): a constant source inside the diagram.

    Ports of the returned Diagram "standing_loop": input `applied_spatial_force` (optional
    extra disturbances, as the station's); outputs `robot_state` ([q; v]), `contact_state`
    (32, locosoil.systems.soil.contact_state), `actuation` (18, N m), `body_poses`.

    Returns:
        (diagram, info, loggers): loggers is a dict "state", "contact_state", "actuation".
    """
    params = params or JointPdParams()
    builder = DiagramBuilder()
    robot = None if scenario.robot == DEFAULT_ROBOT else LoadRobotSpec(scenario.robot)
    station, info = MakeStation(scenario, meshcat=meshcat, robot=robot, allow_height_map=True)
    builder.AddSystem(station)
    plant = station.GetSubsystemByName("plant")
    context = plant.CreateDefaultContext()
    if robot is None:
        tau_ff, _ = StaticBalance(plant, context)
        q0 = RobotGeometry().standing_positions()
        if scenario.target is not None:  # the arm to the target by inverse kinematics
            for joint, angle in zip(("arm_base_yaw", "arm_shoulder_pitch", "arm_elbow"),
                                    ArmInverseKinematics(scenario.target)):
                q0[joint] = angle
        q_d = np.array([DefaultAngle(plant, name, q0[name], scenario) for name in ACTUATED_JOINTS])
        gains = None
    else:  # another robot: its spec's standing pose, the gain rule (RobotPdGains)
        if scenario.target is not None:
            raise ParameterError(f"target with robot {robot.name!r}: the arm's inverse kinematics are the paper "
                                 "robot's so far; allowed no target")
        model = RobotModelIn(plant, robot)
        legs = FootPoints(plant, robot, model)
        tau_ff, _ = StaticBalance(plant, context, [(leg[2].body_frame(), leg[3]) for leg in legs])
        actuated = [plant.get_joint_actuator(a).joint().name() for a in plant.GetJointActuatorIndices()]
        missing = [j for j in actuated if j not in robot.standing]
        if missing:
            raise ParameterError(f"robot {robot.name}: standing has no value for the actuated joint(s) "
                                 f"{', '.join(missing)}: allowed a position for every actuated joint")
        q_d = np.array([DefaultAngle(plant, j, robot.standing[j], scenario) for j in actuated])
        gains = RobotPdGains(plant, robot, RobotScales(plant, context, robot, model), params)
    pd = builder.AddSystem(JointPdController(plant, params, tau_ff, gains))
    pd.set_name("joint_pd_controller")
    desired = builder.AddSystem(ConstantVectorSource(q_d))
    desired.set_name("standing_pose")
    builder.Connect(desired.get_output_port(), pd.GetInputPort("desired_joint_positions"))
    builder.Connect(station.GetOutputPort("state"), pd.GetInputPort("state"))
    builder.Connect(pd.GetOutputPort("actuation"), station.GetInputPort("actuation"))
    builder.ExportInput(station.GetInputPort("applied_spatial_force"), "applied_spatial_force")
    for name, port in (("robot_state", station.GetOutputPort("state")),
                       ("contact_state", station.GetOutputPort("contact_state")),
                       ("actuation", pd.GetOutputPort("actuation")), ("body_poses", station.GetOutputPort("body_poses"))):
        builder.ExportOutput(port, name)
    period = 5 * info.time_step
    loggers = AddLoggers(builder, {
        "state": station.GetOutputPort("state"),
        "contact_state": station.GetOutputPort("contact_state"),
        "actuation": pd.GetOutputPort("actuation"),
    }, period)
    diagram = builder.Build()
    diagram.set_name("standing_loop")
    return diagram, info, loggers


def DefaultAngle(plant, joint: str, standing: float, scenario) -> float:
    """The PD's target of a joint: its standing angle, or on a ground map the put-down's (the legs
    reach the ground under their hips, diagrams/builders/put_down.py)."""
    if scenario.ground is None or not _Shaped(scenario.ground):
        return standing
    return float(plant.GetJointByName(joint).get_default_angle())


def _Shaped(ground) -> bool:
    h = ground.height
    return h.slope is not None or bool(h.steps) or h.rough is not None or h.grid is not None


@dataclasses.dataclass
class StandResult:
    terrain: str
    time_step: float  # s
    scheme: str
    duration: float  # s
    realtime_factor: float  # simulated s per wall-clock s
    sinkage: dict  # leg -> m, mean over the last SETTLE_WINDOW (along the ground's normal)
    sinkage_analytic: dict  # leg -> m, the closed form of the foot's load: (load / K_N)^(1/n), or Bekker's
    foot_load: dict  # leg -> N, mean normal force (f_z on flat ground; f . n on a ground map)
    trunk_height: float  # m, final mean p_WB_z
    trunk_height_change: float  # m, final minus initial
    trunk_tilt_max_deg: float  # deg, from world z (flat) or from the ground's normal under the feet (a map)
    foot_slip_max: float  # m
    finite: bool  # the state stayed finite
    ee_final: list = None  # m, mean p_WE over the last SETTLE_WINDOW
    ee_error_abs: list = None  # m per axis vs scenario.target, when one is set
    soil_model: str = "spring_damper"  # or "bekker"
    foot_radius: float = None  # m, the Bekker pad's radius (None: the spring-damper's point foot)
    robot: str = DEFAULT_ROBOT  # the robot spec's name or file (models/robots/)
    foot_soil: dict = None  # leg -> the soil under the foot at the end (a ground map's patch, or the terrain)
    success: bool = True  # finite, tilt <= MAX_TILT_DEG, every foot within the legs' sinkage bound
    failure: str = ""  # why not, in one line

    def to_json(self) -> dict:
        return dataclasses.asdict(self)


def RunStand(scenario: Scenario, meshcat=None) -> StandResult:
    """Simulates the standing baseline for scenario.duration s (paced at scenario.realtime_rate
    when scenario.visualize and a `meshcat` are given)."""
    diagram, info, loggers = BuildStandingLoop(scenario, meshcat=meshcat)
    simulator = Simulator(diagram)
    if scenario.visualize and meshcat is not None:
        simulator.set_target_realtime_rate(scenario.realtime_rate)
    t0 = time.perf_counter()  # from Initialize: a paced run's clock starts there
    with OneBlasThread():
        simulator.Initialize()
        simulator.AdvanceTo(scenario.duration)
    wall = time.perf_counter() - t0
    root = simulator.get_context()
    xs = loggers["state"].FindLog(root)
    cs = loggers["contact_state"].FindLog(root)
    result = SummarizeStand(info, scenario.duration, wall, xs.sample_times(), xs.data(), cs.data(),
                            scenario.controller.leg.max_sinkage)
    result.robot = scenario.robot
    if scenario.robot != DEFAULT_ROBOT:  # the end effector's log is the paper robot's (its frame's name)
        return result
    plant = diagram.GetSubsystemByName("station").GetSubsystemByName("plant")
    times = xs.sample_times()
    last = xs.data()[:, times >= times[-1] - SETTLE_WINDOW]
    ee = metrics.end_effector_positions(plant, last).mean(axis=1)
    result.ee_final = ee.tolist()
    if scenario.target is not None:
        result.ee_error_abs = np.abs(ee - np.asarray(scenario.target)).tolist()
    return result


def SummarizeStand(info: StationInfo, duration, wall, times, x, contact, max_sinkage: float = 0.05) -> StandResult:
    """A StandResult from the logs (pure). `max_sinkage` (m): the deepest a foot may stand and
    the legs still work (the leg MPC's bound, controller.leg.max_sinkage)."""
    finite = bool(np.all(np.isfinite(x)))
    sink, analytic, load, under = {}, {}, {}, {}
    g = info.ground
    normals = []
    for leg in LEG_NAMES:
        d = metrics.window_mean(times, contact_field(contact, leg, "d"), SETTLE_WINDOW)
        f = metrics.window_mean(times, foot_force(contact, leg), SETTLE_WINDOW)
        p = foot_position(contact, leg)[:, -1]
        n = np.array([0.0, 0.0, 1.0]) if g is None or g.height_map is None else g.height_map.normal(p[0], p[1])
        soil = info.soil if g is None else g.soil_at(info.soil, p[0], p[1])
        normals.append(n)
        sink[leg], load[leg], under[leg] = float(d), float(f @ n), soil.name
        analytic[leg] = float(soil.static_sinkage(max(load[leg], 0.0)))
    n_mean = np.mean(normals, axis=0)
    tilt = tilt_from_ground(x[0:4], (n_mean / np.linalg.norm(n_mean))[:, None])
    height = x[6]
    slip = max(float(metrics.foot_slip(contact, leg).max()) for leg in LEG_NAMES)
    result = StandResult(
        terrain=info.soil.name,
        time_step=info.time_step,
        scheme=info.scheme,
        duration=float(duration),
        realtime_factor=float(duration / wall) if wall > 0 else float("inf"),
        sinkage=sink,
        sinkage_analytic=analytic,
        foot_load=load,
        trunk_height=float(metrics.window_mean(times, height, SETTLE_WINDOW)),
        trunk_height_change=float(metrics.window_mean(times, height, SETTLE_WINDOW) - height[0]),
        trunk_tilt_max_deg=float(np.degrees(tilt.max())),
        foot_slip_max=slip,
        finite=finite,
        soil_model=getattr(info.soil, "model", "spring_damper"),
        foot_radius=getattr(info.soil, "foot_radius", None),
        foot_soil=under,
    )
    deepest = max(sink.values())
    if not finite:
        result.success, result.failure = False, "the state diverged"
    elif deepest > max_sinkage:
        result.success = False
        result.failure = (f"the feet sink {deepest:.3f} m ({max(analytic.values()):.3f} m in closed form), deeper "
                          f"than the {max_sinkage:g} m the legs work with (controller.leg.max_sinkage)")
    elif result.trunk_tilt_max_deg > MAX_TILT_DEG:
        result.success = False
        result.failure = f"the trunk tilted {result.trunk_tilt_max_deg:.1f} deg (> {MAX_TILT_DEG:g} deg)"
    return result
