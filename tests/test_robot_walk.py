"""Another robot walking (issue 22): the Unitree B1 + Z1 and Go2 + Z1 trot, recover from a push by
stepping and fetch a target on soft soil through the paper robot's walking loop, which reads the legs from the plant (systems.multibody.serial_leg.
RobotLegs: the actuation order and the named foot frames any robot spec's plant has), with the
feet's spheres, and the walk's settings scaled by the gain rule (systems/locomotion/walk_gains.py)."""

import math

import numpy as np
import pytest

from locosoil.diagrams.builders.realistic_robot import MakeControllerPlant
from locosoil.diagrams.builders.walking import RunWalk, WalkPlan, WalkSettings
from locosoil.diagrams.scenario.robot import RobotSizes, RobotWalk
from locosoil.diagrams.scenario.schema import Scenario
from locosoil.models.robots.loader import FootPoints, StandingPlant
from locosoil.models.robots.spec import LoadRobotSpec
from locosoil.systems.locomotion.gait_schedule import GAIT_TABLE
from locosoil.systems.multibody.serial_leg import NominalFeet, RobotLegs, SerialChainArrays
from locosoil.systems.multibody.leg_kinematics import LegChain
from locosoil.models.robots.robot import LEG_NAMES, PerturbedGeometry, RobotGeometry


@pytest.mark.parametrize("name", ["b1_z1", "go2_z1"])
def test_the_legs_read_from_a_robots_plant_are_its_specs(name, example_robot_data):
    """RobotLegs (what the swing legs, the soil estimator and the put-down read) gives the same
    serial chains as the spec's own feet (FootPoints, what the soil reads)."""
    spec = LoadRobotSpec(name)
    plant, _, model = StandingPlant(spec)
    radii = [leg.foot.radius for leg in spec.legs.by_name().values()]
    for a, b in zip(SerialChainArrays(plant, RobotLegs(plant, radii)), SerialChainArrays(plant, FootPoints(plant, spec, model))):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("seed", [None, 0, 1, 2])
def test_the_paper_robots_nominal_feet_are_its_hips(seed):
    """The nominal footholds (each foot with its leg straight) are the paper robot's hips to the
    bit, as its footholds were before any other robot was built, under a model error's link
    lengths too (seeded PerturbedGeometry: its standing feet are off the hips by up to 1.5 mm)."""
    geometry = RobotGeometry() if seed is None else PerturbedGeometry(seed, 0.1, 0.02, 0.05)
    plant = MakeControllerPlant(geometry)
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
    # The gripper's impedance by the arm's mass (s_a), and on the Go2 its spec's override (0.1, with its reason).
    s_a = {n: RobotSizes(LoadRobotSpec(n))[0]["arm_mass"] / 5.0 for n in ("b1_z1", "go2_z1")}
    b1 = RobotWalk(Scenario(robot="b1_z1"), walk)[2].impedance
    assert b1.kp == pytest.approx(walk.impedance.kp * s_a["b1_z1"], rel=1e-12) and b1.kr == walk.impedance.kr
    assert scaled.impedance.kp == pytest.approx(walk.impedance.kp * s_a["go2_z1"] * 0.1, rel=1e-12)
    assert scaled.impedance.kd == pytest.approx(walk.impedance.kd * s_a["go2_z1"] * 0.1, rel=1e-12)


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


@pytest.mark.parametrize("name, impulse, direction", [("b1_z1", 36.5, 180.0), ("go2_z1", 12.8, 90.0)])
def test_a_unitree_robot_recovers_from_a_push_by_stepping(name, impulse, direction, example_robot_data):
    """Issue 22's push target on one case per robot: a velocity change of 0.6 m/s (36.5 N s
    backwards on the 60.9 kg B1 + Z1, 12.8 N s to the left on the 21.3 kg Go2 + Z1; 50 N s is the
    paper robot's), held on sand by stepping: no fall, tilt under 10 deg, at rest again by the
    end (measured: B1 tilt 1.2 deg, at rest 0.9 s after the push; Go2 2.5 deg, 0.74 s, which at
    the rule's gripper impedance, without its spec's override, never came to rest)."""
    import dataclasses

    from locosoil.diagrams.builders.push_recovery import PushRecoveryRun, PushScenario

    s = dataclasses.replace(PushScenario("sand", impulse, direction), robot=name)
    r, _ = PushRecoveryRun("sand", impulse, direction, scenario=s)
    assert r.held and not r.fell and r.robot == name, r.failure
    assert r.steps > 0 and r.trunk_tilt_max_deg <= 10.0


def test_a_unitree_robot_fetches_a_target_two_metres_away(example_robot_data):
    """Issue 22's fetch target: the stance planned in the arm's own workspace (its reach's share
    of the paper's 1.10 of 1.80 m, checked by Drake's InverseKinematics), walked to, and the target
    reached within 1 mm per axis (measured 0.04 mm; the plan and the walk are the paper robot's,
    the speed by the gait's Froude rule)."""
    from locosoil.diagrams.builders.fetch import PlanFetch, RunFetch

    s = Scenario(robot="go2_z1", terrain="sand")
    plan = PlanFetch([2.0, 0.3, 0.6], robot=LoadRobotSpec("go2_z1"))
    r, _ = RunFetch(s, plan)
    assert r.success and not r.fell and r.robot == "go2_z1", r.failure
    assert max(r.error_abs) <= 1e-3, r.error_abs


def test_a_robots_loco_suite_is_the_papers_scaled_to_it(example_robot_data):
    """`reproduce --robot R --suite loco`: the paper's 20 cases, each R's, its fetch targets at
    heights moved into R's arm's band (each one planned: PlanFetch refuses what it cannot fetch),
    its hold and carry at the paper's speeds times sqrt(l / 0.8) and the payload by the arm's mass."""
    import json

    from locosoil.diagrams.builders.fetch import PlanFetch
    from locosoil.diagrams.experiments.loco_suite import CARRY, LocoCases

    spec = LoadRobotSpec("go2_z1")
    cases = LocoCases(robot="go2_z1")
    assert len(cases) == 20 and all(c.scenario.robot == "go2_z1" for c in cases)
    for c in cases[:3]:
        PlanFetch(json.loads(c.task)["target"], robot=spec)
    carry = json.loads(cases[4].task)
    scales = RobotSizes(spec)[0]
    assert carry["speed"] == pytest.approx(CARRY["speed"] * math.sqrt(scales["leg_length"] / 0.8), abs=1e-4)
    assert carry["payload"] == pytest.approx(CARRY["payload"] * scales["arm_mass"] / 5.0, abs=1e-4)
    assert cases[4].scenario.payload == carry["payload"]
