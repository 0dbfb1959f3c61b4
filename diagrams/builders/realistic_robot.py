"""The realistic robot's wiring: the scenario's `realism:` options (`diagrams.scenario.realism`,
where each factor and its source is described) between the station and the controllers; and what
the controllers believe the robot, its soil and its ground are (their own plant, mass, soil
model and height map)."""

import dataclasses

from locosoil.diagrams.scenario.schema import Scenario
from locosoil.models.robots.robot import RobotGeometry
from locosoil.models.soils.terrains import terrain
from locosoil.systems.sensing.joint_encoders import EncoderParams


def ControllerGeometry(scenario):
    """The RobotGeometry of the controllers' model: the nominal one, or perturbed (model_error)."""
    from locosoil.models.robots.robot import PerturbedGeometry, RobotGeometry

    r = scenario.realism
    if not r.on("model_error"):
        return RobotGeometry()
    m = r.model
    return PerturbedGeometry(scenario.random_seed, m.mass, m.com, m.length)


def MakeControllerPlant(geometry: RobotGeometry = RobotGeometry(), robot=None, model_error=None):
    """The controllers' own model of the robot: a finalized continuous MultibodyPlant of
    `geometry` (the nominal robot, or a model error's), or of the RobotSpec `robot` (`model_error`:
    (seed, mass, com, length), AddRobotFromSpec's). It has the
    simulated plant's state layout but none of the scenario's disturbances (no payload), which is
    what makes them unknown to the controllers."""
    from pydrake.multibody.plant import MultibodyPlant

    from locosoil.models.robots.robot import AddRobot

    plant = MultibodyPlant(0.0)
    plant.set_name("controller_plant")
    if robot is not None:
        from locosoil.models.robots.loader import AddRobotFromSpec

        AddRobotFromSpec(plant, robot, model_error=model_error)
    else:
        AddRobot(plant, geometry)
    plant.Finalize()
    return plant


def ControllerRobot(scenario: Scenario, robot):
    """(plant, foot radii (m, or None: point feet), mass (kg)) of what the controllers believe the
    robot is: the paper robot's ControllerGeometry (perturbed under model error), or the spec `robot`
    (its URDF's masses, trunk centre of mass and joint origins perturbed under model error by the same
    numbers: models.robots.urdf_text.PerturbUrdf)."""
    if robot is None:  # the geometry's mass, as summed before any other robot was built (to the bit)
        geometry = ControllerGeometry(scenario)
        return MakeControllerPlant(geometry), None, geometry.total_mass
    from locosoil.diagrams.scenario.robot import ControllerModelError

    plant = MakeControllerPlant(robot=robot, model_error=ControllerModelError(scenario))
    radii = [leg.foot.radius for leg in robot.legs.by_name().values()]
    return plant, radii, plant.CalcTotalMass(plant.CreateDefaultContext())


def ControllerSoil(scenario: Scenario):
    """The soil of the leg MPC's model: controller_model.terrain with its stiffnesses scaled by
    (1 + controller_model.stiffness_error)."""
    m = scenario.controller_model
    base = terrain(m.terrain)
    return terrain(m.terrain, K_N=base.K_N * (1.0 + m.stiffness_error), K_H=base.K_H * (1.0 + m.stiffness_error))


def ControllerTerrain(scenario, info):
    """The ground's shape as the controllers see it: the station's height map with the realism's
    error field (seeded by the scenario's random_seed), or None on flat ground."""
    from locosoil.systems.sensing.terrain_view import PerceivedMap

    true_map = info.ground.height_map if info.ground is not None else None
    return PerceivedMap(true_map, scenario.realism.map_error(), scenario.random_seed + 7919)


@dataclasses.dataclass
class RealismPorts:
    measured: object  # OutputPort: the state the controllers read
    actuation: object  # InputPort: where the whole-body command's actuation goes
    target_inputs: list  # InputPorts that take the task's target (world): the servo's and the camera's
    arm_target: object = None  # OutputPort: the arm MPC's target (the servo's), or None: the task's own
    estimated: object = None  # OutputPort: the sensors' state (logged), or None
    # OutputPort: the joint torques the actuators deliver (the robot's joint torque sensing), or
    # None: the command is what the joints get
    applied_torque: object = None
    # InputPort: the estimator's sensed ground forces on the feet (12, N, world; a walking loop
    # connects its soil estimator's force observer), or None
    foot_forces: object = None


def AddRealism(builder, station, info, scenario, controller_plant, contact=None, camera: bool = True,
               camera_start: float = 0.0, terrain=None, legs=None) -> RealismPorts:
    """Adds the scenario's realism between the station and the controllers. `contact` (an
    OutputPort of stance flags) feeds the estimator; None: all feet in stance (standing). `legs`:
    another robot's (serial_leg.RobotLegs of the controllers' plant), for the estimator's
    kinematics; None: the paper robot's.
    `terrain`: the ground's shape as the robot sees it (the estimator's ground), None: flat.
    `camera` False leaves the camera out whatever the realism says (a loop without a reach
    target: walking); `camera_start` (s): the servo uses the frames taken from then on (a
    fetch's reach)."""
    from pydrake.math import RigidTransform
    from pydrake.systems.sensors import Accelerometer, Gyroscope

    from locosoil.models.robots.robot import actuated_joint_indices, effort_limits, floating_body
    from locosoil.systems.sensing.actuator_model import ActuatorModel
    from locosoil.systems.sensing.gripper_camera import GripperCamera, latency_frames
    from locosoil.systems.sensing.imu_noise import ImuNoise
    from locosoil.systems.sensing.joint_encoders import JointEncoders
    from locosoil.systems.sensing.terrain_range import TerrainRangeSensor
    from locosoil.systems.sensing.trunk_state_estimator import TrunkStateEstimator
    from locosoil.systems.sensing.visual_servo_target import VisualServoTarget

    r, seed = scenario.realism, scenario.random_seed
    true_plant = station.GetSubsystemByName("plant")
    nq, nv = true_plant.num_positions(), true_plant.num_velocities()
    state = station.GetOutputPort("state")
    measured, actuation = state, station.GetInputPort("actuation")
    estimated = applied = foot_forces = None
    targets, arm_target = [], None
    if r.on("encoders") or r.on("estimator"):
        enc_p = r.encoder if r.on("encoders") else EncoderParams(bits=0, noise=0.0, velocity_cutoff=None)
        enc = builder.AddNamedSystem("joint_encoders", JointEncoders(nq, nv, enc_p, seed, info.time_step))
        builder.Connect(state, enc.GetInputPort("state"))
        if r.on("estimator"):
            trunk = floating_body(true_plant)
            g = true_plant.gravity_field().gravity_vector()
            acc = builder.AddNamedSystem("accelerometer", Accelerometer(trunk, RigidTransform(), g))
            gyro = builder.AddNamedSystem("gyroscope", Gyroscope(trunk, RigidTransform()))
            for sensor in (acc, gyro):
                builder.Connect(station.GetOutputPort("body_poses"), sensor.GetInputPort("body_poses"))
                builder.Connect(station.GetOutputPort("body_spatial_velocities"),
                                sensor.GetInputPort("body_spatial_velocities"))
            builder.Connect(station.GetOutputPort("body_spatial_accelerations"),
                            acc.GetInputPort("body_spatial_accelerations"))
            # The IMU's output (the mean over its period) is emitted one plant step before the
            # estimator's tick, as the encoders' samples (every plant step) are.
            imu = builder.AddNamedSystem("imu_noise", ImuNoise(r.imu, seed, info.time_step))
            builder.Connect(acc.get_output_port(), imu.GetInputPort("acceleration"))
            builder.Connect(gyro.get_output_port(), imu.GetInputPort("angular_velocity"))
            # The estimator integrates each IMU output over its period: it ticks with the IMU.
            ekf = builder.AddNamedSystem("state_estimator", TrunkStateEstimator(controller_plant, r.ekf, r.imu.period,
                                                                                terrain, seed, legs))
            builder.Connect(imu.GetOutputPort("measured_acceleration"), ekf.GetInputPort("measured_acceleration"))
            builder.Connect(imu.GetOutputPort("measured_angular_velocity"),
                            ekf.GetInputPort("measured_angular_velocity"))
            for name in ("joint_positions", "joint_velocities"):
                builder.Connect(enc.GetOutputPort(name), ekf.GetInputPort(name))
            builder.Connect(state, ekf.GetInputPort("state"))
            if contact is not None:  # walking: the stance flags, and the trunk's range to the ground
                builder.Connect(contact, ekf.GetInputPort("contact"))
                rng = builder.AddNamedSystem("terrain_range", TerrainRangeSensor(
                    nq, nv, info.ground.height_map if info.ground is not None else None, r.range_sensor, seed))
                builder.Connect(state, rng.GetInputPort("state"))
                builder.Connect(rng.GetOutputPort("trunk_height_above_ground"), ekf.GetInputPort("trunk_height_above_ground"))
            measured = state if r.shadow_estimator else ekf.GetOutputPort("estimated_state")
            estimated = ekf.GetOutputPort("estimated_state")
            foot_forces = ekf.GetInputPort("foot_forces")
        else:
            measured = estimated = enc.GetOutputPort("measured_state")
    if r.on("actuators"):
        vi = actuated_joint_indices(true_plant)[1]  # each actuator's joint rate (the actuation order)
        act = builder.AddNamedSystem("actuators", ActuatorModel(len(vi), effort_limits(true_plant), info.time_step,
                                                                r.actuator, nq, nv, vi))
        builder.Connect(state, act.GetInputPort("state"))
        builder.Connect(act.GetOutputPort("actuation"), station.GetInputPort("actuation"))
        actuation = act.GetInputPort("actuation")
        applied = act.GetOutputPort("actuation")
    if r.on("camera") and camera:
        cam = builder.AddNamedSystem("gripper_camera", GripperCamera(true_plant, r.camera_params, seed))
        builder.Connect(state, cam.GetInputPort("state"))
        servo = builder.AddNamedSystem("visual_servo", VisualServoTarget(controller_plant, r.camera_params.rate,
                                                                         r.camera_gain, latency_frames(r.camera_params),
                                                                         camera_start))
        builder.Connect(measured, servo.GetInputPort("state"))
        builder.Connect(cam.GetOutputPort("measured_offset"), servo.GetInputPort("measured_offset"))
        targets, arm_target = [servo.GetInputPort("target"), cam.GetInputPort("target")], servo.GetOutputPort("target")
    return RealismPorts(measured, actuation, targets, arm_target, estimated, applied, foot_forces)


def MpcOutput(builder, scenario, mpc, port_name: str, time_step: float):
    """The port of `mpc`'s output `port_name` as the robot receives it: delayed by the compute
    latency when the realism's `compute` factor is on (a ComputeLatency named
    "<mpc>_compute_latency", fed the MPC's own status when measured), else the MPC's port."""
    port = mpc.GetOutputPort(port_name)
    r = scenario.realism
    if not r.on("compute"):
        return port
    from locosoil.systems.sensing.compute_latency import ComputeLatency

    lat = builder.AddNamedSystem(f"{mpc.get_name()}_compute_latency",
                                 ComputeLatency(port.size(), time_step, r.compute_latency))
    builder.Connect(port, lat.GetInputPort("command"))
    if lat.HasInputPort("status"):
        builder.Connect(mpc.GetOutputPort("status"), lat.GetInputPort("status"))
    return lat.GetOutputPort("command")

