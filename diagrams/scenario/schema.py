"""Typed scenarios, loaded with Drake's `yaml_load_typed` (the hardware_sim idiom).

A scenario file holds several named scenarios; `LoadScenario(filename=..., scenario_name=...,
scenario_text=...)` reads one, applies inline YAML overrides on top and checks every field.
Every field has a default, so `Scenario()` is the built-in default. The scenario carries
everything a run needs, the controllers' settings included (`controller`: the leg MPC, the arm
MPC and the whole-body command); the CLI only overrides the fields whose flags were passed.
Every file a user passes (scenario files, terrain files) is checked the same way: a YAML syntax
error, an unknown field or a value out of range is one ParameterError naming the file and the
line or field.
"""


import dataclasses
import math
from pathlib import Path
from typing import Optional

import yaml
from pydrake.common.yaml import yaml_load, yaml_load_typed

from locosoil.models.errors import ParameterError
from locosoil.models.soils.terrains import TERRAIN_NAMES, SoilParameters, terrain
from locosoil.diagrams.scenario.soils import ResolveSoil, SoilOverrides, load_terrain_file  # noqa: F401 (re-exported)
from locosoil.diagrams.scenario.ground import Ground, ResolveGround
from locosoil.diagrams.scenario.realism import Realism, ValidateRealism
from locosoil.models.yaml_files import check_yaml_fields, read_yaml_file, yaml_error
from locosoil.systems.control.arm_motion_mpc import ArmMotionMpcParams
from locosoil.systems.control.leg_force_mpc import LegForceMpcParams
from locosoil.systems.control.whole_body_command import WholeBodyCommandParams

SCENARIOS_DIR = Path(__file__).resolve().parents[1] / "scenarios"  # diagrams/scenarios/: named scenarios (YAML data)
SOLVERS = ("daqp", "osqp", "clarabel")  # the MPCs' QP solvers (systems.control.linear_mpc)
PAPER_TIME_STEP = 5e-4  # s, Table II simulation sampling time


@dataclasses.dataclass
class Push:
    """An impulsive push on the trunk: `impulse` N s along `direction` (world), spread evenly over
    [time, time + duration) and applied at the trunk's centre of mass."""

    impulse: float = 0.0  # N s; 0: no push
    direction: list[float] = dataclasses.field(default_factory=lambda: [0.0, 1.0, 0.0])  # world
    time: float = 2.5  # s
    duration: float = 0.01  # s


@dataclasses.dataclass
class StateNoise:
    """Zero-mean Gaussian noise on the state the controllers read, drawn afresh every plant step
    from (random_seed, step): positions (trunk position, trunk orientation as a small rotation,
    joint angles) and velocities."""

    position: float = 0.0  # sigma, m and rad
    velocity: float = 0.0  # sigma, m/s and rad/s


@dataclasses.dataclass
class ControllerModel:
    """What the controllers' models assume, whatever the ground is."""

    terrain: str = "sand"  # the soil of the leg MPC's model (a Table I name)
    stiffness_error: float = 0.0  # the model's K_N and K_H are (1 + error) x the terrain's


@dataclasses.dataclass
class Faults:
    """Injected faults."""

    mpc_failure: Optional[list[float]] = None  # [t0, t1] s: every MPC solve fails in it


@dataclasses.dataclass
class ControllerConfig:
    """The one controller configuration used for every terrain (the soil its model assumes is
    `controller_model`: sand by default, whatever the ground)."""

    leg: LegForceMpcParams = dataclasses.field(default_factory=LegForceMpcParams)  # the leg-force MPC
    arm: ArmMotionMpcParams = dataclasses.field(default_factory=ArmMotionMpcParams)  # the arm-motion MPC
    command: WholeBodyCommandParams = dataclasses.field(default_factory=WholeBodyCommandParams)  # damping, wrist PD
    # The walking loops (walk, fetch, push, courses): each foot's soil learnt online (systems/
    # estimation) feeds the leg MPC's soil model and friction pyramids; False: the fixed model
    # (controller_model.terrain, leg.friction). The reach loop's standing feet keep the fixed model.
    adapt: bool = True


@dataclasses.dataclass
class Scenario:
    """One simulation case. Units SI; the world frame has z up, origin on the undeformed ground."""

    robot: str = "paper"  # a built-in robot (models/robots/<name>.yaml) or a robot spec file; only
    # `stand` builds another robot than the paper's so far
    terrain: str = "sand"  # a Table I or Bekker catalogue name, or a YAML file of SoilOverrides fields
    soil: SoilOverrides = dataclasses.field(default_factory=SoilOverrides)  # overrides
    soil_scheme: str = "implicit"  # "implicit" (backward-Euler soil) or "explicit"
    time_step: Optional[float] = None  # s; None: 0.5 ms (paper), or the explicit bound if lower
    duration: float = 2.0  # s of simulated time
    initial_trunk_xyz: Optional[list[float]] = None  # m, p_WB at t = 0; None: feet on z = 0
    target: Optional[list[float]] = None  # m, p_W of the end-effector target (reach runs)
    # deg, the gripper's orientation R_WE as roll, pitch, yaw (Drake's RollPitchYaw: R = Rz Ry Rx) at
    # the target (reach, fetch) or while it is held (walk: hold in world; carry: in the trunk frame as
    # it stands at the start); None: the position alone (the paper's task)
    target_rpy: Optional[list[float]] = None
    random_seed: int = 0  # seed of every random draw in the run
    visualize: bool = False  # a live Meshcat view of the run (the CLI's --meshcat); its URL is printed
    realtime_rate: float = 1.0  # target real-time rate while visualize is on (0: as fast as it goes)
    controller: ControllerConfig = dataclasses.field(default_factory=ControllerConfig)  # the MPCs' settings
    # Disturbances and faults (all off by default).
    push: Push = dataclasses.field(default_factory=Push)
    payload: float = 0.0  # kg, a point mass at the gripper that the controllers do not know
    state_noise: StateNoise = dataclasses.field(default_factory=StateNoise)
    controller_model: ControllerModel = dataclasses.field(default_factory=ControllerModel)
    faults: Faults = dataclasses.field(default_factory=Faults)
    # The robot: ideal (the paper's protocol: exact state, model = plant) or realistic (sensors, an
    # estimator, actuators, model error, a camera; diagrams.scenario.realism).
    realism: Realism = dataclasses.field(default_factory=Realism)
    # The ground's shape and soil patches (diagrams/scenario/ground.py); None: flat at z = 0, one soil.
    ground: Optional[Ground] = None


def _bad(field: str, value, allowed: str):
    raise ParameterError(f"{field} = {value!r} is out of range: allowed {allowed}")


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _vector(field: str, v, n: int = 3, unit: str = "m"):
    if not (isinstance(v, (list, tuple)) and len(v) == n and all(_number(x) for x in v)):
        _bad(field, v, f"{n} finite numbers ({unit})")


def ValidateScenario(s: Scenario) -> None:
    """Raises ParameterError naming the first field outside its range."""
    if s.robot != "paper":
        from locosoil.models.robots.spec import LoadRobotSpec

        LoadRobotSpec(s.robot)  # a wrong name, a missing file or a broken field: one line
    ResolveSoil(s)
    if s.ground is not None:
        ResolveGround(s.ground)  # a bad map, patch or soil: one line naming the field
    if s.soil_scheme not in ("implicit", "explicit"):
        raise ParameterError(f"soil_scheme = {s.soil_scheme!r} is unknown: allowed implicit, explicit")
    if s.time_step is not None and not (math.isfinite(s.time_step) and 0 < s.time_step <= 0.01):
        raise ParameterError(f"time_step = {s.time_step!r} is out of range: allowed (0, 0.01] s")
    if not (math.isfinite(s.duration) and s.duration > 0):
        raise ParameterError(f"duration = {s.duration!r} is out of range: allowed a finite value > 0 (s)")
    for field in ("initial_trunk_xyz", "target"):
        v = getattr(s, field)
        if v is not None:
            _vector(field, v)
    if s.target_rpy is not None:
        _vector("target_rpy", s.target_rpy, unit="deg")
        if not all(-360.0 <= a <= 360.0 for a in s.target_rpy):
            _bad("target_rpy", s.target_rpy, "3 angles in [-360, 360] deg")
    if s.initial_trunk_xyz is not None and not 0.2 <= s.initial_trunk_xyz[2] <= 2.0:
        _bad("initial_trunk_xyz", s.initial_trunk_xyz, "a height (z) in [0.2, 2] m")
    if not (isinstance(s.random_seed, int) and not isinstance(s.random_seed, bool) and s.random_seed >= 0):
        _bad("random_seed", s.random_seed, "an integer >= 0")
    p = s.push
    if not (_number(p.impulse) and 0.0 <= p.impulse <= 1000.0):
        _bad("push.impulse", p.impulse, "a finite value in [0, 1000] N s")
    _vector("push.direction", p.direction, unit="world, not all zero")
    if not any(p.direction):
        _bad("push.direction", p.direction, "3 finite numbers, not all zero")
    if not (_number(p.time) and p.time >= 0.0):
        _bad("push.time", p.time, "a finite value >= 0 (s)")
    if not (_number(p.duration) and 0.0 < p.duration <= 0.1):
        _bad("push.duration", p.duration, "(0, 0.1] s")
    if not (_number(s.payload) and 0.0 <= s.payload <= 20.0):
        _bad("payload", s.payload, "a finite value in [0, 20] kg")
    for field in ("position", "velocity"):
        v = getattr(s.state_noise, field)
        if not (_number(v) and 0.0 <= v <= 1.0):
            _bad(f"state_noise.{field}", v, "a finite sigma in [0, 1] (m, rad; m/s, rad/s)")
    m = s.controller_model
    if m.terrain not in TERRAIN_NAMES:
        raise ParameterError(f"controller_model.terrain = {m.terrain!r} is unknown: allowed {', '.join(TERRAIN_NAMES)}")
    if not (_number(m.stiffness_error) and -0.9 <= m.stiffness_error <= 10.0):
        _bad("controller_model.stiffness_error", m.stiffness_error, "a finite value in [-0.9, 10] (fraction)")
    if not isinstance(s.visualize, bool):
        _bad("visualize", s.visualize, "true or false")
    _check_range("realtime_rate", s.realtime_rate, 0.0, 100.0, "(0: as fast as it goes)")
    ValidateController(s.controller)
    ValidateRealism(s.realism)
    w = s.faults.mpc_failure
    if w is not None:
        _vector("faults.mpc_failure", w, 2, "s")
        if not 0.0 <= w[0] < w[1]:
            _bad("faults.mpc_failure", w, "[t0, t1] with 0 <= t0 < t1 (s)")


def LoadScenario(
    filename: Optional[str] = None,
    scenario_name: Optional[str] = None,
    scenario_text: str = "{}",
    defaults: Optional[Scenario] = None,
    validate: bool = True,
) -> Scenario:
    """Reads a scenario: `defaults`, then the named one from `filename`, then `scenario_text`.

    Args:
        filename: a YAML file of named scenarios (a mapping name -> Scenario fields), or None.
        scenario_name: which one; required with `filename`.
        scenario_text: inline YAML overrides, e.g. "{terrain: gravel, duration: 3}".
        defaults: the starting point (default Scenario()); it is not mutated.
        validate: False leaves the final check to the caller (the CLI, after its flags).

    Raises:
        ParameterError: a field out of range, or a YAML field that does not parse.
    """
    result = dataclasses.replace(defaults) if defaults is not None else Scenario()
    try:
        raw_text = yaml_load(data=scenario_text) if scenario_text.strip() else {}
    except (RuntimeError, yaml.YAMLError) as e:
        raise ParameterError(f"--scenario-text does not parse as YAML: {yaml_error(e)}") from None
    if raw_text is not None and not isinstance(raw_text, dict):
        raise ParameterError(f"scenario text = {scenario_text!r} is out of range: allowed a YAML mapping of fields")
    check_yaml_fields(raw_text or {}, Scenario)
    if filename is not None:
        raw_file = read_yaml_file(filename, "scenario file")
        if not isinstance(raw_file, dict) or scenario_name not in raw_file:
            names = ", ".join(raw_file) if isinstance(raw_file, dict) else "none"
            raise ParameterError(f"scenario_name = {scenario_name!r} is not in {filename}: allowed {names}")
        check_yaml_fields(raw_file[scenario_name] or {}, Scenario, "", label=f"scenario file {filename}: ")
    if filename is not None:
        where = f"scenario file {filename} ({scenario_name}): "
        try:
            result = yaml_load_typed(schema=Scenario, filename=filename, child_name=scenario_name, defaults=result)
        except (RuntimeError, ValueError, TypeError, yaml.YAMLError) as e:
            raise ParameterError(f"{where}{str(e).splitlines()[0]}") from None
        try:  # what the file says, checked before the inline overrides, so the error names it
            ValidateScenario(result)
        except ParameterError as e:
            raise ParameterError(f"{where}{e}") from None
    try:
        result = yaml_load_typed(schema=Scenario, data=scenario_text, defaults=result)
    except (RuntimeError, ValueError, TypeError, yaml.YAMLError) as e:
        raise ParameterError(f"--scenario-text: {str(e).splitlines()[0]}") from None
    if validate:
        ValidateScenario(result)
    return result


def _check_range(field: str, value, lo: float, hi: float, unit: str, lo_open: bool = False):
    ok = _number(value) and (lo < value if lo_open else lo <= value) and value <= hi
    if not ok:
        _bad(field, value, f"{'(' if lo_open else '['}{lo:g}, {hi:g}] {unit}".rstrip())


def _check_horizon(field: str, h):
    _check_range(f"{field}.period", h.period, 0.0, 0.5, "s", lo_open=True)
    for name, v in (("prediction", h.prediction), ("control", h.control)):
        if not (isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 100):
            _bad(f"{field}.{name}", v, "an integer in [1, 100] (steps)")
    if h.control > h.prediction:
        _bad(f"{field}.control", h.control, f"an integer in [1, prediction = {h.prediction}] (steps)")


def ValidateController(c: ControllerConfig, path: str = "controller") -> None:
    """Raises ParameterError naming the first controller field outside its range."""
    leg, arm, cmd = c.leg, c.arm, c.command
    if not isinstance(c.adapt, bool):
        raise ParameterError(f"{path}.adapt = {c.adapt!r} is out of range: allowed true or false")
    _check_horizon(f"{path}.leg.horizon", leg.horizon)
    _check_horizon(f"{path}.arm.horizon", arm.horizon)
    for name in ("q_position", "q_orientation", "q_velocity", "q_angular_velocity", "r_rate", "r_reference"):
        _check_range(f"{path}.leg.{name}", getattr(leg, name), 0.0, 1e12, "(a weight >= 0)")
    _check_range(f"{path}.leg.friction", leg.friction, 0.0, 2.0, "(mu)", lo_open=True)
    _check_range(f"{path}.leg.f_min", leg.f_min, 0.0, 1e4, "N")
    _check_range(f"{path}.leg.f_max", leg.f_max, leg.f_min, 1e5, "N (>= f_min)", lo_open=True)
    _check_range(f"{path}.leg.max_sinkage", leg.max_sinkage, 0.0, 1.0, "m", lo_open=True)
    _check_range(f"{path}.leg.observer_gain", leg.observer_gain, 0.0, 1.0, "(fraction per tick)")
    _check_range(f"{path}.leg.relinearize_distance", leg.relinearize_distance, 0.0, 1.0, "m")
    _check_range(f"{path}.leg.relinearize_angle", leg.relinearize_angle, 0.0, 3.2, "rad")
    for name in ("q_position", "q_velocity", "r_rate"):
        _check_range(f"{path}.arm.{name}", getattr(arm, name), 0.0, 1e12, "(a weight >= 0)")
    _check_range(f"{path}.arm.f_max", arm.f_max, 0.0, 1e4, "N", lo_open=True)
    _check_range(f"{path}.arm.observer_gain", arm.observer_gain, 0.0, 1.0, "(fraction per tick)")
    _check_range(f"{path}.arm.relinearize_angle", arm.relinearize_angle, 0.0, 3.2, "rad")
    _check_range(f"{path}.arm.relinearize_mobility", arm.relinearize_mobility, 0.0, 1e3, "(a fraction >= 0)")
    _check_range(f"{path}.arm.approach_time", arm.approach_time, 0.0, 60.0, "s")
    _check_range(f"{path}.arm.replan_distance", arm.replan_distance, 0.0, 10.0, "m")
    for name, p in (("leg", leg), ("arm", arm)):
        if p.solver not in SOLVERS:
            raise ParameterError(f"{path}.{name}.solver = {p.solver!r} is unknown: allowed {', '.join(SOLVERS)}")
    for name in ("leg_damping", "arm_damping", "wrist_kp", "wrist_kd"):
        _check_range(f"{path}.command.{name}", getattr(cmd, name), 0.0, 1e4, "(>= 0, SI)")
    _check_range(f"{path}.command.period", cmd.period, 0.0, 0.5, "s", lo_open=True)
    periods = {leg.horizon.period, arm.horizon.period, cmd.period}
    if len(periods) > 1:  # one controller clock: the MPCs tick together and the command counts their ticks
        raise ParameterError(f"{path}.arm.horizon.period = {arm.horizon.period!r} and {path}.command.period = "
                             f"{cmd.period!r} are out of range: allowed equal to {path}.leg.horizon.period = "
                             f"{leg.horizon.period!r} (one controller period)")
