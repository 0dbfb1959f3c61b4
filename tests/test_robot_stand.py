"""Another robot than the paper's standing on the soil (issue 22's first target): the Unitree
B1 + Z1 and Go2 + Z1, built from their specs, stand on every Table I soft soil with each foot's
sinkage within 1 % of the closed form of its own load; the gain rule gives the paper robot its
own gains back; what is not built for them yet is refused in one line."""

from pathlib import Path

import numpy as np
import pytest

from locosoil.diagrams.builders.stand import RunStand
from locosoil.diagrams.cli.main import main
from locosoil.diagrams.scenario.schema import Scenario
from locosoil.models.robots.loader import RobotFacts, RobotScales, StandingPlant
from locosoil.models.robots.spec import LoadRobotSpec
from locosoil.models.soils.terrains import SOFT_TERRAINS
from locosoil.systems.control.joint_pd_controller import JointPdParams, RobotPdGains

GRAVITY = 9.81


@pytest.mark.parametrize("robot", ["b1_z1", "go2_z1"])
@pytest.mark.parametrize("terrain", SOFT_TERRAINS)
def test_a_unitree_robot_stands_at_the_closed_form_sinkage(robot, terrain, example_robot_data):
    r = RunStand(Scenario(robot=robot, terrain=terrain, duration=1.5))
    assert r.success and r.finite and r.robot == robot, r.failure
    mass = RobotFacts(LoadRobotSpec(robot))["mass_kg"]
    # The feet carry the weight (the soil's vertical forces sum to m g: 0.1 % for the settling).
    assert sum(r.foot_load.values()) == pytest.approx(mass * GRAVITY, rel=1e-3)
    for leg, d in r.sinkage.items():
        # The bar: each foot's sinkage within 1 % of (load / K_N)^(1/n) of its load
        # (measured: 5e-4 or better).
        assert d == pytest.approx(r.sinkage_analytic[leg], rel=0.01), leg
    assert r.trunk_tilt_max_deg < 0.5  # level: measured 0.01 deg or less
    assert r.foot_slip_max < 1e-3  # m: measured 0.04 mm or less


BEKKER = ("lete_sand", "dry_sand", "sandy_loam", "clayey_soil")
@pytest.mark.parametrize("robot, terrain", [(r, t) for r in ("b1_z1", "go2_z1") for t in BEKKER])
def test_a_unitree_robot_stands_on_the_bekker_soils(robot, terrain, example_robot_data):
    """Put down at each foot's closed-form static sinkage, it stays there: each foot's sinkage
    within 1 % of the Bekker closed form of its load (the issue's bar; measured 3e-4 or better:
    the put-down's loads are those of the pose it finds, PUT_DOWN_ITERATIONS)."""
    r = RunStand(Scenario(robot=robot, terrain=terrain, duration=1.5))
    assert r.success and r.soil_model == "bekker", r.failure
    for leg, d in r.sinkage.items():
        assert d == pytest.approx(r.sinkage_analytic[leg], rel=0.01), leg


def test_the_gain_rule_gives_the_paper_robot_its_own_gains():
    spec = LoadRobotSpec("paper")
    plant, ctx, model = StandingPlant(spec)
    kp, kd = RobotPdGains(plant, spec, RobotScales(plant, ctx, spec, model))
    p = JointPdParams()
    want_kp = [p.leg_kp] * 12 + [p.arm_kp] * 3 + [p.wrist_kp] * 3
    want_kd = [p.leg_kd] * 12 + [p.arm_kd] * 3 + [p.wrist_kd] * 3
    # The arm's reach is sampled (1.79999997 m against 1.8): 2e-8 relative.
    np.testing.assert_allclose(kp, want_kp, rtol=1e-7)
    np.testing.assert_allclose(kd, want_kd, rtol=1e-7)


def test_the_gains_scale_with_the_robot(example_robot_data):
    """Go2 + Z1: legs by (m l) against the paper's (75 kg, 0.8 m), the arm by (m_arm r_arm)."""
    spec = LoadRobotSpec("go2_z1")
    plant, ctx, model = StandingPlant(spec)
    s = RobotScales(plant, ctx, spec, model)
    kp, _ = RobotPdGains(plant, spec, s)
    names = [plant.get_joint_actuator(a).joint().name() for a in plant.GetJointActuatorIndices()]
    leg = kp[names.index("FL_thigh_joint")]
    assert leg == pytest.approx(3000.0 * s["mass"] * s["leg_length"] / (75.0 * 0.8), rel=1e-12)
    assert s["leg_length"] == pytest.approx(0.426, abs=1e-6)  # thigh 0.213 + calf 0.213 (go2.urdf)
    assert kp[names.index("joint1")] == pytest.approx(600.0 * s["arm_mass"] * s["arm_reach"] / (5.0 * 1.8), rel=1e-12)
    # The arm's mass outboard of joint1, from z1.urdf itself: every link's but link00 (its base).
    import xml.etree.ElementTree as ET
    from locosoil.models.robots.loader import ResolveUrdf

    root = ET.parse(ResolveUrdf(spec, "arm_urdf")[0]).getroot()
    outboard = sum(float(link.find("inertial/mass").get("value")) for link in root.findall("link")
                   if link.get("name") not in ("world", "link00") and link.find("inertial/mass") is not None)
    assert s["arm_mass"] == pytest.approx(outboard, rel=1e-12)


@pytest.mark.parametrize("args, message", [
    (["fetch", "--robot", "go2_z1", "--target", "2.0", "0.0", "1.0"], "--target = [2.0, 0.0, 1.0] is too high to reach "
     "from a stance: allowed heights 0.344 to 0.755 m (elevation -15 to 30 deg at 0.542 m from the shoulder)"),
    (["reach", "--robot", "go2_z1", "--ground", "GROUND"], "ground.height with robot 'go2_z1': a height map is built"),
    (["reach", "--robot", "go2_z1", "--target", "1.5", "0.0", "0.5"],
     "target = [1.5, 0.0, 0.5] is unreachable by robot go2_z1: 1.400 m from the shoulder at [0.1, 0.0, 0.4839]; "
     "allowed 0.097 to 0.842 m"),
    (["reproduce", "--robot", "b1_z1", "--random-targets", "3"], "--random-targets = 3 with --robot b1_z1: another "
     "robot's"),
    (["stand", "--robot", "b1_z1", "--scenario-text", "{target: [0.5, 0.0, 0.8]}"],
     "target with robot 'b1_z1': the arm's inverse"),
    (["stand", "--robot", "anymal"], "robot 'anymal' is not a built-in robot: allowed paper, b1_z1, go2_z1"),
    (["stand", "--robot", "SPEC:floating_body: base=>floating_body: trunk"],
     "robot b1_z1: floating_body = 'trunk' is not the URDF's free base: allowed base"),
    (["stand", "--robot", "SPEC:[FL_hip_joint, FL_thigh_joint, FL_calf_joint]=>[FL_thigh_joint, FL_hip_joint, FL_calf_joint]"],
     "robot b1_z1: legs.front_left.joints = ['FL_thigh_joint', 'FL_hip_joint', 'FL_calf_joint']: the path from"),
])
def test_what_another_robot_lacks_yet_is_one_line(args, message, capsys, example_robot_data, tmp_path):
    if "GROUND" in args:  # a height map: a 10 deg slope
        (tmp_path / "ground.yaml").write_text("height:\n  slope: {grade_deg: 10.0, direction_deg: 0.0, start: [1.0, 0.0]}\n")
        args = [str(tmp_path / "ground.yaml") if a == "GROUND" else a for a in args]
    if args[-1].startswith("SPEC:"):  # a copy of b1_z1.yaml with one edit (old=>new), its URDF the same
        old, new = args[-1][5:].split("=>")
        text = (Path(LoadRobotSpec("b1_z1").spec_dir) / "b1_z1.yaml").read_text()
        assert old in text
        (tmp_path / "b1_z1.yaml").write_text(text.replace(old, new, 1))
        args = args[:-1] + [str(tmp_path / "b1_z1.yaml")]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and err.count("\n") == 0
