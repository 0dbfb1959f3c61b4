"""The robot spec: what locosoil needs to know of a quadruped with an arm, in one YAML file per robot
(`models/robots/<name>.yaml`, in the format a user writes for their own robot), loaded with Drake's
`yaml_load_typed` into `RobotSpec` after its fields are checked (an unknown field, a wrong type:
one line naming the field's path, exit 2 at the command line).

Fields (lengths in m, angles in rad, torques in N m, damping in N m s/rad):
- `urdf`: the URDF (`UrdfSource`): a `path` relative to the spec file, or inside an installed Python
  distribution (`distribution`: its name on PyPI; `path` relative to its install root), and the
  `packages` that its `package://` URIs name (each a folder, resolved the same way);
- `arm_urdf` and `mount` (optional): an arm in a URDF of its own, welded to the base's `mount.parent`
  body at `xyz`, `rpy` (its root link `mount.child`; a `world` link the arm's URDF welds itself to is
  dropped);
- `floating_body`: the URDF's root link, which becomes the free body;
- `legs`: front_left, front_right, rear_left, rear_right, each three `joints` from the trunk out
  (abduction, hip, knee) and a `foot` (`body`, `offset` in that body, `radius`);
- `arm`: its `joints` (6 or 7, base to wrist), `locked` joints (held at their standing value, e.g. a
  gripper) and the `end_effector` (`body`, `offset`);
- `standing`: the standing pose, joint -> position (every leg and arm joint);
- what the URDF lacks, each with its `source`: `actuators` (joints without a transmission),
  `effort_limits`, `damping`;
- `source`, `license`, `description`: where the model comes from, for `locosoil robots`.
The checks against the URDF itself (a joint, body or frame it does not have) are the loader's
(`models/robots/loader.py`).
"""


import dataclasses
import math
from pathlib import Path
from typing import Dict, List, Optional

from locosoil.models.errors import ParameterError

ROBOTS_DIR = Path(__file__).resolve().parent
DEFAULT_ROBOT = "paper"
LEG_ORDER = ("front_left", "front_right", "rear_left", "rear_right")


@dataclasses.dataclass
class PackageDir:
    name: str = ""  # the package:// name
    path: str = ""  # its folder: relative to the spec file, or to the distribution's root
    distribution: Optional[str] = None  # an installed Python distribution holding it (None: the spec's folder)


@dataclasses.dataclass
class UrdfSource:
    path: str = ""
    distribution: Optional[str] = None
    packages: List[PackageDir] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class Mount:
    parent: str = ""  # the base's body the arm is welded to
    child: str = ""  # the arm's root link
    xyz: List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])  # m, in the parent body
    rpy: List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])  # rad


@dataclasses.dataclass
class PointOnBody:
    body: str = ""
    offset: List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])  # m, in the body's frame
    radius: float = 0.0  # m (a foot's sphere; 0 for a point)


@dataclasses.dataclass
class LegSpec:
    joints: List[str] = dataclasses.field(default_factory=list)  # abduction, hip, knee
    foot: PointOnBody = dataclasses.field(default_factory=PointOnBody)


@dataclasses.dataclass
class Legs:
    front_left: LegSpec = dataclasses.field(default_factory=LegSpec)
    front_right: LegSpec = dataclasses.field(default_factory=LegSpec)
    rear_left: LegSpec = dataclasses.field(default_factory=LegSpec)
    rear_right: LegSpec = dataclasses.field(default_factory=LegSpec)

    def by_name(self) -> dict:
        return {name: getattr(self, name) for name in LEG_ORDER}


@dataclasses.dataclass
class ArmSpec:
    joints: List[str] = dataclasses.field(default_factory=list)
    locked: List[str] = dataclasses.field(default_factory=list)
    end_effector: PointOnBody = dataclasses.field(default_factory=PointOnBody)


@dataclasses.dataclass
class JointValues:
    """Per-joint values that the URDF lacks, with where they come from."""

    source: str = ""
    values: Dict[str, float] = dataclasses.field(default_factory=dict)


@dataclasses.dataclass
class Actuators:
    source: str = ""
    joints: List[str] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class GainOverrides:
    """What a robot still needs beyond the gain rule (systems/control/gain_rule.py), with why."""

    reason: str = ""  # the measurement that asked for it
    arm_impedance: float = 1.0  # the walking loop's gripper impedance (position gains) times this


@dataclasses.dataclass
class RobotSpec:
    name: str = ""
    description: str = ""
    source: str = ""
    license: str = ""
    urdf: UrdfSource = dataclasses.field(default_factory=UrdfSource)
    arm_urdf: Optional[UrdfSource] = None
    mount: Optional[Mount] = None
    floating_body: str = ""
    legs: Legs = dataclasses.field(default_factory=Legs)
    arm: ArmSpec = dataclasses.field(default_factory=ArmSpec)
    standing: Dict[str, float] = dataclasses.field(default_factory=dict)
    actuators: Optional[Actuators] = None
    effort_limits: Optional[JointValues] = None
    damping: Optional[JointValues] = None
    gain_overrides: Optional[GainOverrides] = None
    spec_dir: str = ""  # the folder relative paths start from (LoadRobotSpec sets it: the spec file's)

    def leg_joints(self) -> list:
        return [j for leg in self.legs.by_name().values() for j in leg.joints]


def BuiltinRobotNames() -> list:
    """The robots shipped in models/robots/ (their YAML files' stems), the default first."""
    names = sorted(p.stem for p in ROBOTS_DIR.glob("*.yaml"))
    return sorted(names, key=lambda n: n != DEFAULT_ROBOT)


def _SpecPath(name_or_file: str) -> Path:
    text = str(name_or_file)
    if text.endswith((".yaml", ".yml")):
        path = Path(text)
        if not path.is_file():
            raise ParameterError(f"robot {text!r} does not exist")
        return path
    path = ROBOTS_DIR / f"{text}.yaml"
    if not path.is_file():
        raise ParameterError(f"robot {text!r} is not a built-in robot: allowed {', '.join(BuiltinRobotNames())} "
                             "or a spec file (.yaml)")
    return path


def LoadRobotSpec(name_or_file: str = DEFAULT_ROBOT) -> RobotSpec:
    """The spec of a built-in robot (`paper`, `b1_z1`, `go2_z1`) or of a spec file; ParameterError
    (one line, naming the field) on a field the schema lacks, a wrong type or a value out of range."""
    from pydrake.common.yaml import yaml_load_typed

    from locosoil.models.yaml_files import check_yaml_fields, read_yaml_file

    path = _SpecPath(name_or_file)
    data = read_yaml_file(str(path), "robot spec")
    label = f"robot spec {path.name}: "
    check_yaml_fields(data, RobotSpec, label=label, kind="robot spec")
    spec = yaml_load_typed(schema=RobotSpec, filename=str(path))
    spec.spec_dir = str(path.resolve().parent)
    ValidateRobotSpec(spec, label)
    return spec


def ValidateRobotSpec(spec: RobotSpec, label: str = "") -> None:
    """The checks a spec passes without its URDF: names given, counts, finite numbers, signs."""
    def bad(field, value, allowed):
        raise ParameterError(f"{label}{field} = {value!r} is out of range: allowed {allowed}")

    for field in ("name", "floating_body"):
        if not getattr(spec, field):
            bad(field, getattr(spec, field), "a non-empty name")
    if not spec.urdf.path:
        bad("urdf.path", spec.urdf.path, "a URDF file")
    if (spec.arm_urdf is None) != (spec.mount is None):
        bad("mount" if spec.mount is None else "arm_urdf", None, "arm_urdf and mount together (or neither)")
    for leg, s in spec.legs.by_name().items():
        if len(s.joints) != 3:
            bad(f"legs.{leg}.joints", s.joints, "three joints (abduction, hip, knee)")
        _CheckPoint(s.foot, f"legs.{leg}.foot", bad)
    if len(spec.arm.joints) not in (6, 7):
        bad("arm.joints", spec.arm.joints, "6 or 7 joints")
    _CheckPoint(spec.arm.end_effector, "arm.end_effector", bad)
    named = spec.leg_joints() + spec.arm.joints + spec.arm.locked
    dup = sorted({j for j in named if named.count(j) > 1})
    if dup:
        bad("legs / arm joints", dup, "each joint once")
    missing = [j for j in spec.leg_joints() + spec.arm.joints if j not in spec.standing]
    if missing:
        bad("standing", f"no value for {', '.join(missing)}", "a position for every leg and arm joint")
    for joint, q in spec.standing.items():
        if not math.isfinite(q):
            bad(f"standing.{joint}", q, "a finite angle (rad)")
    for field, positive in (("effort_limits", True), ("damping", False)):
        values = getattr(spec, field)
        if values is None:
            continue
        if not values.source:
            bad(f"{field}.source", values.source, "where the values come from")
        for joint, v in values.values.items():
            if not (math.isfinite(v) and (v > 0 if positive else v >= 0)):
                bad(f"{field}.values.{joint}", v, "> 0" if positive else ">= 0")
    if spec.gain_overrides is not None:
        g = spec.gain_overrides
        if not g.reason:
            bad("gain_overrides.reason", g.reason, "the measurement that asks for the override")
        if not (math.isfinite(g.arm_impedance) and 0.0 < g.arm_impedance <= 10.0):
            bad("gain_overrides.arm_impedance", g.arm_impedance, "0 < factor <= 10")
    if spec.actuators is not None and not spec.actuators.source:
        bad("actuators.source", spec.actuators.source, "where the actuators come from")
    if spec.mount is not None:
        for field in ("xyz", "rpy"):
            v = getattr(spec.mount, field)
            if len(v) != 3 or not all(math.isfinite(x) for x in v):
                bad(f"mount.{field}", v, "three finite numbers")


def _CheckPoint(point: PointOnBody, field: str, bad) -> None:
    if not point.body:
        bad(f"{field}.body", point.body, "a body of the URDF")
    if len(point.offset) != 3 or not all(math.isfinite(x) for x in point.offset):
        bad(f"{field}.offset", point.offset, "three finite numbers (m)")
    if not (math.isfinite(point.radius) and point.radius >= 0.0):
        bad(f"{field}.radius", point.radius, ">= 0 (m)")
