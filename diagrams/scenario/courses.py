"""Named walking courses (`diagrams/scenarios/courses.yaml`): a scene (terrain and ground map), a
gait, a route of legs walked one after another (each a body-frame velocity held for a distance;
a negative speed walks backwards), and the course's targets. `locosoil walk --course NAME` runs
one; `locosoil walk-matrix --courses` runs them all into the walking benchmark.

A course's fields are checked like a scenario's (an unknown field, a wrong type, a bad ground: one
line naming it, exit 2).
"""

import dataclasses
from pathlib import Path
from typing import List, Optional

import yaml
from pydrake.common.yaml import yaml_load_typed

from locosoil.diagrams.scenario.ground import Ground
from locosoil.models.errors import ParameterError
from locosoil.models.yaml_files import check_yaml_fields, read_yaml_file

COURSES_FILE = Path(__file__).resolve().parents[1] / "scenarios" / "courses.yaml"


@dataclasses.dataclass
class CourseLeg:
    speed: float = 0.0  # m/s forward (negative: backwards)
    lateral: float = 0.0  # m/s to the left
    distance: float = 0.0  # m along the leg
    hold_ee: str = "trunk"  # the gripper held in the trunk frame (carry) or in "world" (hold)


@dataclasses.dataclass
class CourseTargets:
    speed_error: float = 0.10  # relative, |mean speed error| on every soil region and leg
    tilt_deg: Optional[float] = None  # deg from the ground's own attitude; None: not a target
    slip_per_stance: Optional[float] = None  # m
    edge_strikes: Optional[int] = None  # swing feet that struck a step's edge


@dataclasses.dataclass
class Course:
    description: str = ""
    terrain: str = "sand"  # outside every patch
    ground: Ground = dataclasses.field(default_factory=Ground)
    gait: str = "trot"
    legs: List[CourseLeg] = dataclasses.field(default_factory=list)
    pause: float = 1.0  # s standing (stepping in place) between legs
    targets: CourseTargets = dataclasses.field(default_factory=CourseTargets)


def LoadCourses(path: Path = COURSES_FILE) -> dict:
    """name -> Course, every field checked (one line naming the course and the field)."""
    raw = read_yaml_file(str(path), "courses file")
    if not isinstance(raw, dict):
        raise ParameterError(f"courses file {path}: allowed a mapping of course names to courses")
    out = {}
    for name, fields in raw.items():
        label = f"courses file {path} ({name}): "
        check_yaml_fields(fields or {}, Course, label=label, kind="course")
        try:
            course = yaml_load_typed(schema=Course, data=yaml.safe_dump(fields or {}))
        except (RuntimeError, ValueError, TypeError, yaml.YAMLError) as e:
            raise ParameterError(f"{label}{str(e).splitlines()[0]}") from None
        if not course.legs:
            raise ParameterError(f"{label}legs is empty: allowed one leg or more ({{speed, distance}})")
        for k, leg in enumerate(course.legs):
            if not leg.distance > 0.0 or leg.speed == 0.0 and leg.lateral == 0.0:
                raise ParameterError(f"{label}legs[{k}] = {leg} is out of range: allowed a distance > 0 (m) at a "
                                     "speed or lateral speed other than 0 (m/s)")
        out[name] = course
    return out


def CourseNames() -> list:
    return list(LoadCourses())
