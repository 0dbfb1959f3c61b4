"""Another robot walking (issue 22): the Unitree B1 + Z1 and Go2 + Z1 trot on soft soil through the
paper robot's walking loop, which reads the legs from the plant (systems.multibody.serial_leg.
RobotLegs: the actuation order and the named foot frames any robot spec's plant has), with the
feet's spheres, and the walk's settings scaled by the gain rule (systems/locomotion/walk_gains.py)."""

import math

import numpy as np
import pytest

from locosoil.diagrams.builders.closed_loop import MakeControllerPlant
from locosoil.diagrams.builders.walking import RunWalk, WalkPlan, WalkSettings
from locosoil.diagrams.scenario.robot import RobotSizes, RobotWalk
from locosoil.diagrams.scenario.schema import Scenario
from locosoil.models.robots.loader import FootPoints, StandingPlant
from locosoil.models.robots.spec import LoadRobotSpec
from locosoil.systems.locomotion.gait_schedule import GAIT_TABLE
from locosoil.systems.multibody.serial_leg import NominalFeet, RobotLegs, SerialChainArrays
from locosoil.systems.multibody.leg_kinematics import LegChain
from locosoil.models.robots.robot import LEG_NAMES


@pytest.mark.parametrize("name", ["b1_z1", "go2_z1"])
def test_the_legs_read_from_a_robots_plant_are_its_specs(name, example_robot_data):
    """RobotLegs (what the swing legs, the soil estimator and the put-down read) gives the same
    serial chains as the spec's own feet (FootPoints, what the soil reads)."""
    spec = LoadRobotSpec(name)
    plant, _, model = StandingPlant(spec)
    radii = [leg.foot.radius for leg in spec.legs.by_name().values()]
    for a, b in zip(SerialChainArrays(plant, RobotLegs(plant, radii)), SerialChainArrays(plant, FootPoints(plant, spec, model))):
        np.testing.assert_array_equal(a, b)


def test_the_paper_robots_nominal_feet_are_its_hips():
    """Its standing pose puts each foot under its hip: the nominal footholds are unchanged (to the bit)."""
    plant = MakeControllerPlant()
    assert NominalFeet(plant).tolist() == [LegChain(plant, leg).p_BH[0:2] for leg in LEG_NAMES]


def test_a_smaller_robot_steps_faster_and_shorter_by_the_rule(example_robot_data):
    """The Go2's legs are 0.426 m against the paper's 0.8 m: its trot's period is the paper's
    0.40 s x sqrt(0.426 / 0.8) (the same Froude number), its swing height and step limit
    0.426 / 0.8 of the paper's, its force bound per foot 21.3 / 75 of the paper's."""
    walk = WalkSettings()
    _, config, scaled = RobotWalk(Scenario(robot="go2_z1"), walk)
    s_l = 0.426 / 0.8
    assert scaled.gait.period == pytest.approx(GAIT_TABLE["trot"][0] * math.sqrt(s_l), rel=1e-12)
    assert scaled.gait.swing_height == pytest.approx(walk.gait.swing_height * s_l, rel=1e-12)
    assert scaled.gait.max_step == pytest.approx(walk.gait.max_step * s_l, rel=1e-12)
    mass = RobotSizes(LoadRobotSpec("go2_z1"))[0]["mass"]
    assert mass == pytest.approx(21.306, abs=1e-3)
    assert scaled.f_max == pytest.approx(walk.f_max * mass / 75.0, rel=1e-12)
    assert config.leg.f_max == pytest.approx(2000.0 * mass / 75.0, rel=1e-12)  # the MPC's own bound alike
    assert RobotWalk(Scenario(), walk)[2] is walk  # the paper robot's walk is its own


@pytest.mark.parametrize("name, speed", [("b1_z1", 0.5), ("go2_z1", 0.4)])
def test_a_unitree_robot_trots_on_sand(name, speed, example_robot_data):
    """Issue 22's walking target, 2 m of it (the note has the 5 m runs on every soil): no fall, the
    speed within 5 %, the tilt within 3 deg (measured on 5 m of sand: B1 + Z1 1.4 deg, Go2 + Z1
    2.2 deg; speed errors under 1 %)."""
    walk, duration = WalkPlan("trot", speed, distance=2.0)
    r, _ = RunWalk(Scenario(robot=name, terrain="sand", duration=duration), walk)
    assert r.success and not r.fell and r.robot == name, r.failure
    assert abs(r.speed_error) <= 0.05
    assert r.trunk_tilt_max_deg <= 3.0
    assert r.distance_travelled == pytest.approx(2.0, abs=0.05)
