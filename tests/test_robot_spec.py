"""The robot spec layer (models/robots/spec.py, loader.py) and `locosoil robots`: the paper's spec is
the robot the rest of locosoil builds, the real robots' figures agree with their own URDFs and
SRDFs, and a broken spec is one line naming the field."""

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from locosoil.diagrams.cli.main import main
from locosoil.models.errors import ParameterError
from locosoil.models.robots import robot
from locosoil.models.robots.loader import FootPositions, ResolveUrdf, RobotFacts, StandingPlant
from locosoil.models.robots.spec import BuiltinRobotNames, LoadRobotSpec

REAL = ("b1_z1", "go2_z1")


def _urdf_mass(path: Path) -> float:
    """The sum of the URDF's <inertial><mass> values (read here, not by Drake)."""
    root = ET.parse(path).getroot()
    return sum(float(link.find("inertial/mass").get("value")) for link in root.findall("link")
               if link.find("inertial/mass") is not None)


def test_the_built_in_robots_are_listed_default_first():
    assert BuiltinRobotNames() == ["paper", "b1_z1", "go2_z1"]


def test_the_paper_spec_is_the_robot_the_rest_of_locosoil_builds():
    spec = LoadRobotSpec("paper")
    for leg in robot.LEG_NAMES:
        s = spec.legs.by_name()[leg]
        assert s.joints == [robot.leg_joint_name(leg, j) for j in robot.LEG_JOINTS]
    assert spec.arm.joints == [robot.arm_joint_name(j) for j in robot.ARM_JOINTS]
    assert spec.standing == pytest.approx(robot.RobotGeometry().standing_positions(), abs=0.0)
    facts = RobotFacts(spec)
    # Table II's masses: 50 kg trunk, 4 x 5 kg legs, 5 kg arm.
    assert facts["mass_kg"] == pytest.approx(75.0, abs=1e-9)
    assert facts["dof"] == 24 and facts["actuators"] == 18
    # The closed form of the standing height, 0.075 + 0.8 cos(0.6) (robot.py's docstring).
    assert facts["standing_height_m"] == pytest.approx(0.075 + 0.8 * math.cos(0.6), abs=1e-12)
    # Upper arm and forearm, 0.9 m each, to the wrist centre: the samples come within 1 mm.
    assert 1.8 - 1e-3 < facts["arm_reach_m"] <= 1.8 + 1e-12
    # The foot points are the URDF's foot frames (robot.foot_frame_name), to rounding.
    plant, ctx, model = StandingPlant(spec)
    feet = FootPositions(plant, ctx, spec, model)
    for i, leg in enumerate(robot.LEG_NAMES):
        p = plant.GetFrameByName(robot.foot_frame_name(leg)).CalcPoseInWorld(ctx).translation()
        np.testing.assert_allclose(feet[i], p, atol=1e-12)


@pytest.mark.parametrize("name", REAL)
def test_a_real_robots_mass_is_its_urdfs(name, example_robot_data):
    spec = LoadRobotSpec(name)
    mass = _urdf_mass(ResolveUrdf(spec, "urdf")[0])
    if spec.arm_urdf is not None:
        mass += _urdf_mass(ResolveUrdf(spec, "arm_urdf")[0])
    assert RobotFacts(spec)["mass_kg"] == pytest.approx(mass, rel=1e-12)


@pytest.mark.parametrize("name, srdf_height, tolerance", [
    # The SRDFs' standing states put the root link at these heights; ours is where the feet's
    # spheres (the URDFs' collision radius) touch z = 0. The Go2's SRDF agrees to 1 mm; the B1's
    # SRDF root (0.55 m) sits 22 mm higher than its 0.04 m foot spheres touching the ground give.
    ("go2_z1", 0.335, 1e-3), ("b1_z1", 0.55, 0.025)])
def test_the_standing_height_puts_the_feet_on_the_ground(name, srdf_height, tolerance, example_robot_data):
    spec = LoadRobotSpec(name)
    facts = RobotFacts(spec)
    assert facts["standing_height_m"] == pytest.approx(srdf_height, abs=tolerance)
    plant, ctx, model = StandingPlant(spec)
    feet = FootPositions(plant, ctx, spec, model)
    radius = spec.legs.front_left.foot.radius
    # The four feet at one height in the standing pose (a level stance), and that height is the
    # floating body's minus the standing height, less the radius.
    assert np.ptp(feet[:, 2]) < 1e-9
    assert feet[0, 2] - radius == pytest.approx(-facts["standing_height_m"], abs=1e-12)


def test_go2_gets_its_actuators_and_effort_limits_from_the_spec(example_robot_data):
    spec = LoadRobotSpec("go2_z1")
    plant, _, _ = StandingPlant(spec)
    limits = {plant.get_joint_actuator(a).joint().name(): plant.get_joint_actuator(a).effort_limit()
              for a in plant.GetJointActuatorIndices()}
    for joint, value in spec.effort_limits.values.items():
        assert limits[joint] == value
    assert set(spec.arm.joints) <= set(limits)  # the Z1's own transmissions
    assert "jointGripper" not in limits


def test_the_arm_is_welded_at_the_mount(example_robot_data):
    from pydrake.math import RigidTransform

    spec = LoadRobotSpec("go2_z1")
    plant, ctx, _ = StandingPlant(spec)
    X_WP = plant.GetBodyByName(spec.mount.parent).EvalPoseInWorld(ctx)
    X_WC = plant.GetBodyByName(spec.mount.child).EvalPoseInWorld(ctx)
    X_PC = X_WP.inverse() @ X_WC
    assert X_PC.IsNearlyEqualTo(RigidTransform(spec.mount.xyz), 1e-12)


def _write(tmp_path, base: str, edit) -> str:
    """A copy of the built-in spec `base` with `edit(text)` applied, written beside the spec's URDF
    reference (relative paths made absolute)."""
    src = Path(LoadRobotSpec(base).spec_dir) / f"{base}.yaml"
    text = edit(src.read_text())
    if base == "paper":
        text = text.replace("path: locosoil_robot.urdf", f"path: {src.parent / 'locosoil_robot.urdf'}")
        text = text.replace("path: .}", f"path: {src.parent}}}")
    path = tmp_path / "robot.yaml"
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace("front_left_knee", "front_left_kne"),
     r"^robot paper: legs\.front_left\.joints\[2\] = 'front_left_kne' is not a one-DoF joint of locosoil_robot\.urdf: "
     r"it has arm_base_yaw, .*front_left_knee"),
    (lambda t: t.replace("body: arm_gripper", "body: arm_grip"),
     r"^robot paper: arm\.end_effector\.body = 'arm_grip' is not a body of locosoil_robot\.urdf: it has "),
    (lambda t: t.replace("radius: 0.0}}", "radius: -0.01}}", 1),
     r"^robot spec robot\.yaml: legs\.front_left\.foot\.radius = -0\.01 is out of range: allowed >= 0 \(m\)$"),
    (lambda t: t.replace("  arm_elbow: 2.4\n", ""),
     r"^robot spec robot\.yaml: standing = 'no value for arm_elbow' is out of range"),
    (lambda t: t.replace("floating_body: trunk", "floating_body: trunk\nwheels: 4"),
     r"^robot spec robot\.yaml: wheels is an unknown robot spec field: allowed name, "),
    (lambda t: t.replace("joints: [front_left_hip_roll, front_left_hip_pitch, front_left_knee]",
                         "joints: [front_left_hip_roll, front_left_knee]"),
     r"^robot spec robot\.yaml: legs\.front_left\.joints = \[.*\] is out of range: allowed three joints"),
    (lambda t: t.replace("path: locosoil_robot.urdf", "path: nowhere.urdf"),
     r"^robot paper: urdf\.path = .*nowhere\.urdf' does not exist"),
    (lambda t: t.replace("  arm_elbow: 2.4", "  arm_elbow: [2.4]"),
     r"^robot spec robot\.yaml: standing\.arm_elbow = \[2\.4\] is out of range: allowed a number$"),
    (lambda t: t + "gain_overrides: {arm_impedance: 0.1}\n",
     r"^robot spec robot\.yaml: gain_overrides\.reason = '' is out of range: allowed the measurement that asks"),
    (lambda t: t + "gain_overrides: {reason: measured, arm_impedance: 0.0}\n",
     r"^robot spec robot\.yaml: gain_overrides\.arm_impedance = 0\.0 is out of range: allowed 0 < factor <= 10$"),
])
def test_a_broken_spec_is_one_line_naming_the_field(tmp_path, edit, message):
    path = _write(tmp_path, "paper", edit)
    with pytest.raises(ParameterError, match=message) as e:
        RobotFacts(LoadRobotSpec(path))
    assert "\n" not in str(e.value)


def test_a_distribution_that_is_not_installed_says_how_to_get_it(tmp_path):
    path = _write(tmp_path, "paper", lambda t: t.replace("urdf:\n  path:", "urdf:\n  distribution: no-such-dist\n  path:"))
    with pytest.raises(ParameterError, match=r"urdf\.distribution = 'no-such-dist' is not installed: .*pip install"):
        RobotFacts(LoadRobotSpec(path))


def test_the_robots_command_lists_and_writes_json(tmp_path, capsys, example_robot_data):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    for name in BuiltinRobotNames():
        assert name in out
    assert main(["robots", "--robot", "paper", "go2_z1", "--json", "-"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in payload["robots"]] == ["paper", "go2_z1"]
    for r in payload["robots"]:
        assert set(r) >= {"mass_kg", "dof", "standing_height_m", "arm_reach_m", "source", "license", "gain_overrides"}
    assert payload["robots"][0]["gain_overrides"] is None and payload["robots"][1]["gain_overrides"]["arm_impedance"] == 0.1
    assert "go2_z1 gain overrides: arm_impedance x 0.1. The rule scales" in out  # listed with its reason
    assert main(["robots", "--robot", "spot"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "allowed paper, b1_z1, go2_z1 or a spec file" in err
