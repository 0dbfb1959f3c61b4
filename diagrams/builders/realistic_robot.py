"""The realistic robot's wiring: the scenario's `realism:` options (`diagrams.scenario.realism`,
where each factor and its source is described) between the station and the controllers."""

import dataclasses

import numpy as np

from locosoil.systems.sensing.joint_encoders import EncoderParams


def ControllerGeometry(scenario):
    """The RobotGeometry of the controllers' model: the nominal one, or perturbed (model_error)."""
    from locosoil.models.robots.robot import PerturbedGeometry, RobotGeometry

    r = scenario.realism
    if not r.on("model_error"):
        return RobotGeometry()
    m = r.model
    return PerturbedGeometry(scenario.random_seed, m.mass, m.com, m.length)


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


def AddRealism(builder, station, info, scenario, controller_plant, contact=None, camera: bool = True,
               camera_start: float = 0.0, terrain=None) -> RealismPorts:
    """Adds the scenario's realism between the station and the controllers. `contact` (an
    OutputPort of stance flags) feeds the estimator; None: all feet in stance (standing).
    `terrain`: the ground's shape as the robot sees it (the estimator's ground), None: flat.
    `camera` False leaves the camera out whatever the realism says (a loop without a reach
    target: walking); `camera_start` (s): the servo uses the frames taken from then on (a
    fetch's reach)."""
    from pydrake.math import RigidTransform
    from pydrake.systems.sensors import Accelerometer, Gyroscope

    from locosoil.models.robots.robot import effort_limits, floating_body
    from locosoil.systems.sensing.actuator_model import ActuatorModel
    from locosoil.systems.sensing.gripper_camera import GripperCamera, latency_frames
    from locosoil.systems.sensing.imu_noise import ImuNoise
    from locosoil.systems.sensing.joint_encoders import JointEncoders
    from locosoil.systems.sensing.trunk_state_estimator import TrunkStateEstimator
    from locosoil.systems.sensing.visual_servo_target import VisualServoTarget

    r, seed = scenario.realism, scenario.random_seed
    true_plant = station.GetSubsystemByName("plant")
    nq, nv = true_plant.num_positions(), true_plant.num_velocities()
    state = station.GetOutputPort("state")
    measured, actuation = state, station.GetInputPort("actuation")
    estimated = applied = None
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
                                                                                terrain, seed))
            builder.Connect(imu.GetOutputPort("measured_acceleration"), ekf.GetInputPort("measured_acceleration"))
            builder.Connect(imu.GetOutputPort("measured_angular_velocity"),
                            ekf.GetInputPort("measured_angular_velocity"))
            for name in ("joint_positions", "joint_velocities"):
                builder.Connect(enc.GetOutputPort(name), ekf.GetInputPort(name))
            builder.Connect(state, ekf.GetInputPort("state"))
            if contact is not None:
                builder.Connect(contact, ekf.GetInputPort("contact"))
            measured = state if r.shadow_estimator else ekf.GetOutputPort("estimated_state")
            estimated = ekf.GetOutputPort("estimated_state")
        else:
            measured = estimated = enc.GetOutputPort("measured_state")
    if r.on("actuators"):
        B = true_plant.MakeActuationMatrix()
        if not np.array_equal(B[6:, :], np.eye(B.shape[1])):
            raise ValueError("the actuator model expects the actuators in the joints' velocity order")
        act = builder.AddNamedSystem("actuators", ActuatorModel(B.shape[1], effort_limits(true_plant), info.time_step,
                                                                r.actuator, nq, nv))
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
    return RealismPorts(measured, actuation, targets, arm_target, estimated, applied)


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

