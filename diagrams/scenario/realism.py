"""A realistic robot: sensors, a state estimator, actuators, model error and a camera-closed arm
loop, as scenario options (`realism:`); `diagrams.builders.realistic_robot` wires them into a
closed loop.

`realism: {preset: ideal}` (the default, the paper's protocol: the controllers read the exact
state and their model is the plant) or `{preset: realistic}`: every factor on with the numbers
below. Each factor's flag (None: the preset's) and each number may be set on its own, e.g.
`{preset: ideal, actuators: true, actuator: {delay: 0.002}}` (the error budget runs the factors
one at a time this way). The factors and their sources:
- `encoders`: joint encoders of a 14-bit class (0.38 mrad steps, 0.1 mrad noise); the rates
  differenced from the motor-side encoder (19 bits at the joint) and low-passed at 100 Hz, as a
  motor driver does (systems.sensing.joint_encoders);
- `estimator`: a MEMS IMU of the BMI088 class (1.5e-3 m/s^2/sqrt(Hz), 2.5e-4 rad/s/sqrt(Hz),
  ~2 mg and 0.06 deg/s turn-on biases that drift) through Drake's Accelerometer and Gyroscope
  on the trunk (systems.sensing.imu_noise), and the kinematic-inertial EKF of the trunk
  (systems.sensing.trunk_state_estimator) in place of the true trunk state, started from a pose
  drawn around the truth (5 mm in x and y, 0.2 deg roll and pitch, 0.5 deg yaw; 1 sigma) at the
  height of its feet on the ground it sees; walking, a downward range sensor measures the trunk's
  height above the ground at 50 Hz with 5 mm of noise (a depth camera's ground returns at ~0.7 m;
  `range_sensor`, systems.sensing.terrain_range), which the EKF reads against the map it sees;
- `actuators`: 1.5 ms command-to-torque delay, a 100 Hz torque loop, 0.5 N m Coulomb and
  0.05 N m s/rad viscous joint friction (systems.sensing.actuator_model; quadruped actuators of the
  MIT mini-cheetah / ANYdrive class);
- `model_error`: the controllers' model built from masses +-5 %, the trunk's centre of mass
  +-5 mm per axis and link lengths +-0.5 % (uniform, `models.robots.robot.PerturbedGeometry`, seeded by
  the scenario's random_seed);
- `camera`: the gripper and the target seen in the trunk frame at 30 Hz, 33 ms latency, 1 mm
  noise, through a hand-eye calibration off by 1.5 mm and 0.2 deg per axis (seeded; systems.sensing.
  gripper_camera), closing the arm's loop (systems.sensing.visual_servo_target);
- `compute`: each MPC's output applied `compute_latency` after the state it was computed from
  (default 2 ms: the walking leg MPC's p99 solve time with daqp, scaled to an 11.5x-floor
  machine and rounded up to the plant step), or after each tick's own measured solve time (`compute_latency: measured`); the
  fast loops (swing legs, impedance, whole-body command) are not delayed
  (systems.sensing.compute_latency).
Joint torques are taken as commanded by the controllers; the soil estimator reads the torques
the actuators deliver (the joint torque sensing of the robot's drives).
On a ground map the controllers see the ground's shape as perception gives it: the true map plus a
seeded, band-limited error field (0.5 m wavelengths) of `map_noise` m at its largest (default
under `realistic` 1 cm, an elevation map's typical error; 0 under `ideal`); never its soils
(systems.sensing.terrain_view).
"""

import dataclasses
from typing import Optional, Union

import numpy as np

from locosoil.models.errors import ParameterError
from locosoil.systems.sensing.actuator_model import ActuatorParams
from locosoil.systems.sensing.gripper_camera import CameraParams
from locosoil.systems.sensing.imu_noise import ImuParams
from locosoil.systems.sensing.joint_encoders import EncoderParams
from locosoil.systems.sensing.terrain_range import RangeParams
from locosoil.systems.sensing.trunk_state_estimator import EstimatorParams

PRESETS = ("ideal", "realistic")
FACTORS = ("encoders", "estimator", "actuators", "model_error", "camera", "compute")
# s: each MPC's output reaches the robot this long after the state it read: the walking leg MPC's
# p99 solve time with daqp (2.11-2.28 ms in `bench` on a machine whose plant-only floor is 9.76x,
# 1.8-1.9 ms scaled to the 11.5x floor the targets are stated at), rounded up to the plant step.
DEFAULT_COMPUTE_LATENCY = 0.002
DEFAULT_MAP_NOISE = 0.01  # m, the realistic robot's height-map error at its largest


@dataclasses.dataclass
class ModelErrorParams:
    mass: float = 0.05  # fraction, uniform +-
    com: float = 0.005  # m, uniform +- per axis, the trunk's centre of mass
    length: float = 0.005  # fraction, uniform +-, thigh, shank and arm links


@dataclasses.dataclass
class Realism:
    preset: str = "ideal"  # ideal (the paper's protocol) or realistic (every factor on)
    encoders: Optional[bool] = None  # None: the preset's
    estimator: Optional[bool] = None
    actuators: Optional[bool] = None
    model_error: Optional[bool] = None
    camera: Optional[bool] = None
    compute: Optional[bool] = None
    encoder: EncoderParams = dataclasses.field(default_factory=EncoderParams)
    imu: ImuParams = dataclasses.field(default_factory=ImuParams)
    ekf: EstimatorParams = dataclasses.field(default_factory=EstimatorParams)
    # With the estimator, walking: the trunk's height above the ground from a downward range sensor
    range_sensor: RangeParams = dataclasses.field(default_factory=RangeParams)
    actuator: ActuatorParams = dataclasses.field(
        default_factory=lambda: ActuatorParams(delay=0.0015, bandwidth=100.0, coulomb=0.5, viscous=0.05))
    model: ModelErrorParams = dataclasses.field(default_factory=ModelErrorParams)
    camera_params: CameraParams = dataclasses.field(default_factory=CameraParams)
    camera_gain: float = 0.3  # per frame, the servo's filter of the model's error
    # s, or "measured": each tick's own solve time (not repeatable; systems.sensing.compute_latency)
    compute_latency: Union[float, str] = DEFAULT_COMPUTE_LATENCY
    # The estimator in the shadow: it runs and is logged, the controllers read the true state
    # (to measure the estimator alone, without its errors fed back).
    shadow_estimator: bool = False
    # m, the perceived height map's error at its largest; None: the preset's (0 ideal, DEFAULT_MAP_NOISE realistic)
    map_noise: Optional[float] = None

    def on(self, factor: str) -> bool:
        """Whether `factor` (one of FACTORS) is on: its flag, else (None) the preset's."""
        flag = getattr(self, factor)
        return self.preset == "realistic" if flag is None else bool(flag)

    def is_ideal(self) -> bool:
        return not any(self.on(f) for f in FACTORS)

    def map_error(self) -> float:
        """m: the perceived height map's error at its largest."""
        if self.map_noise is not None:
            return float(self.map_noise)
        return DEFAULT_MAP_NOISE if self.preset == "realistic" else 0.0


def RealismPreset(name: str, only: Optional[str] = None) -> Realism:
    """The preset `name`; with `only`, the ideal robot with that one factor on (error budget)."""
    if name not in PRESETS:
        raise ParameterError(f"--realism {name!r} is unknown: allowed {', '.join(PRESETS)}")
    r = Realism(preset=name)
    if only is not None:
        if only not in FACTORS:
            raise ParameterError(f"realism factor {only!r} is unknown: allowed {', '.join(FACTORS)}")
        r = Realism(preset="ideal", **{only: True})
    return r


def ValidateRealism(r: Realism) -> None:
    def bad(field, value, allowed):
        raise ParameterError(f"realism.{field} = {value!r} is out of range: allowed {allowed}")

    if r.preset not in PRESETS:
        raise ParameterError(f"realism.preset = {r.preset!r} is unknown: allowed {', '.join(PRESETS)}")
    for f in FACTORS:
        if getattr(r, f) not in (None, True, False):
            bad(f, getattr(r, f), "true, false or null (the preset's)")
    c = r.compute_latency
    if c != "measured" and not (isinstance(c, (int, float)) and not isinstance(c, bool) and 0.0 <= c <= 0.1):
        bad("compute_latency", c, "[0, 0.1] s or measured")
    v_c = r.encoder.velocity_cutoff
    if v_c is not None and not (isinstance(v_c, (int, float)) and 1.0 <= v_c <= 1000.0):
        bad("encoder.velocity_cutoff", v_c, "[1, 1000] Hz or null (the true rates)")
    checks = [("encoder.bits", r.encoder.bits, 0, 32), ("encoder.velocity_bits", r.encoder.velocity_bits, 1, 40), ("encoder.noise", r.encoder.noise, 0, 0.1),
              ("imu.accel_noise", r.imu.accel_noise, 0, 1),
              ("imu.gyro_noise", r.imu.gyro_noise, 0, 1), ("actuator.delay", r.actuator.delay, 0, 0.05),
              ("actuator.bandwidth", r.actuator.bandwidth, 0, 10000), ("actuator.coulomb", r.actuator.coulomb, 0, 50),
              ("actuator.viscous", r.actuator.viscous, 0, 50), ("model.mass", r.model.mass, 0, 0.5),
              ("model.com", r.model.com, 0, 0.05), ("model.length", r.model.length, 0, 0.1),
              ("camera_params.noise", r.camera_params.noise, 0, 0.1), ("camera_params.latency", r.camera_params.latency, 0, 0.2),
              ("camera_params.rate", r.camera_params.rate, 1, 1000), ("camera_gain", r.camera_gain, 1e-3, 1),
              ("camera_params.hand_eye_position", r.camera_params.hand_eye_position, 0, 0.05),
              ("camera_params.hand_eye_rotation", r.camera_params.hand_eye_rotation, 0, 0.1),
              ("imu.period", r.imu.period, 1e-4, 0.02), ("ekf.foot_noise", r.ekf.foot_noise, 0, 1),
              ("ekf.kinematic_noise", r.ekf.kinematic_noise, 1e-6, 0.1),
              ("ekf.foot_velocity_noise", r.ekf.foot_velocity_noise, 1e-6, 10),
              ("ekf.stance_settle", r.ekf.stance_settle, 0, 1), ("ekf.slip_gate", r.ekf.slip_gate, 1e-3, 100),
              ("ekf.ground_noise", r.ekf.ground_noise, 0, 1), ("ekf.touch_force", r.ekf.touch_force, 1, 1e4),
              ("ekf.sink_gate", r.ekf.sink_gate, 1e-3, 100), ("ekf.shallow_depth", r.ekf.shallow_depth, 0, 1),
              ("actuator.stribeck_speed", r.actuator.stribeck_speed, 1e-6, 10),
              ("range_sensor.noise", r.range_sensor.noise, 0, 1), ("range_sensor.period", r.range_sensor.period, 1e-3, 10),
              ("ekf.range_noise", r.ekf.range_noise, 1e-6, 1)]
    if r.map_noise is not None:
        checks.append(("map_noise", r.map_noise, 0, 0.2))
    for field, v, lo, hi in checks:
        if not (isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) and lo <= v <= hi):
            bad(field, v, f"[{lo:g}, {hi:g}]")
