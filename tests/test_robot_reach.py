"""Another robot's reach loop (issue 22): the Unitree B1 + Z1 and Go2 + Z1 through the paper
robot's controllers, which read the robot from the plant (the actuation order, the named foot and
end-effector frames the loader gives any spec), with gains by one rule from the robot's sizes;
their Table-III-style suites written down from their arms' workspaces."""

import dataclasses

import numpy as np
import pytest

from locosoil.diagrams.builders.closed_loop import RunReach, ScenarioTarget
from locosoil.diagrams.experiments.table_iii import RobotSuiteFile, RobotSuiteText, RobotTableIIICases
from locosoil.diagrams.scenario.schema import ControllerConfig, Scenario
from locosoil.models.errors import ParameterError
from locosoil.models.robots import robot as paper
from locosoil.models.robots.loader import StandingPlant
from locosoil.models.robots.spec import LoadRobotSpec
from locosoil.models.robots.workspace import IK_TOLERANCE, StandingArm
from locosoil.systems.control.gain_rule import GainFactors, ScaledControllerConfig
from locosoil.models.robots.robot import PAPER_SCALES

REAL = ["b1_z1", "go2_z1"]


def test_the_gain_rule_gives_the_paper_robot_its_own_settings_and_scales_forces_by_weight():
    config = ControllerConfig()
    assert ScaledControllerConfig(config, PAPER_SCALES) == config  # every factor exactly 1
    half = dict(PAPER_SCALES, mass=37.5, arm_mass=2.5)
    k = GainFactors(half)
    assert k == {"force": 0.5, "arm_force": 0.5, "leg_load": 0.5, "arm_load": 0.5}
    scaled = ScaledControllerConfig(config, half)
    # Half the weight: half the force bounds, and four times the force weights, so that the
    # half-size forces that hold the half-weight robot cost what the paper robot's do.
    assert scaled.leg.f_max == config.leg.f_max / 2 and scaled.leg.f_min == config.leg.f_min / 2
    assert scaled.leg.r_rate * 0.5**2 == pytest.approx(config.leg.r_rate, rel=1e-15)
    assert scaled.arm.f_max == config.arm.f_max / 2 and scaled.arm.r_rate == pytest.approx(4 * config.arm.r_rate)
    assert scaled.command.wrist_kp == config.command.wrist_kp / 2
    # The soil's limits stay: they are the soil's, not the robot's.
    assert (scaled.leg.max_sinkage, scaled.leg.friction) == (config.leg.max_sinkage, config.leg.friction)


@pytest.mark.parametrize("name", ["paper"] + REAL)
def test_every_robot_plant_reads_as_the_paper_robots(name, example_robot_data):
    """The controllers' conventions hold for every spec: the legs' actuators first (LEG_NAMES, each
    from the trunk out), then the arm's; 24 degrees of freedom (a locked gripper welded); frames
    named as the paper robot's at the spec's foot and end-effector points."""
    spec = LoadRobotSpec(name)
    plant, ctx, model = StandingPlant(spec)
    assert plant.num_velocities() == 24 and plant.num_actuators() == 18
    names = [plant.get_joint_actuator(a).joint().name() for a in plant.GetJointActuatorIndices()]
    assert names == spec.leg_joints() + list(spec.arm.joints)
    _, vi = paper.actuated_joint_indices(plant)
    assert list(paper.leg_velocity_indices(plant)) == [plant.GetJointByName(j).velocity_start() for j in spec.leg_joints()]
    assert list(paper.arm_joint_indices(plant)[1]) == [plant.GetJointByName(j).velocity_start() for j in spec.arm.joints]
    assert paper.floating_body(plant).name() == spec.floating_body
    for leg, s in spec.legs.by_name().items():
        p = plant.GetFrameByName(paper.foot_frame_name(leg)).CalcPoseInWorld(ctx).translation()
        expected = plant.CalcPointsPositions(ctx, plant.GetBodyByName(s.foot.body).body_frame(), s.foot.offset,
                                             plant.world_frame())[:, 0]
        np.testing.assert_allclose(p, expected, atol=1e-15)
    for joint in spec.arm.locked:  # welded at its standing value
        assert plant.GetJointByName(joint).num_velocities() == 0


@pytest.mark.parametrize("name", REAL)
def test_the_arms_inverse_kinematics_reaches_its_targets_and_refuses_the_rest(name, example_robot_data):
    arm = StandingArm(LoadRobotSpec(name))
    target = arm.shoulder + np.array([0.45, -0.1, 0.2])
    q = arm.solve_ik(target)
    assert q is not None
    # Forward kinematics of the solution: at the target to the constraint's tolerance (1 um), plus
    # the solver's feasibility tolerance (1e-6).
    assert np.max(np.abs(arm.end_effector(q) - target)) <= IK_TOLERANCE + 1e-6
    with pytest.raises(ParameterError, match="is unreachable by robot"):
        arm.check_reachable(arm.shoulder + np.array([0.0, 0.0, 0.9 * arm.reach + 0.2]))


@pytest.mark.parametrize("name", REAL)
def test_a_robots_suite_file_is_what_its_workspace_gives(name, example_robot_data):
    """The suite file is written down (reviewable, diffable) and never stale: it is the text the
    rule writes from the robot's spec today, each target inside the arm's workspace."""
    spec = LoadRobotSpec(name)
    assert RobotSuiteFile(name).read_text() == RobotSuiteText(spec)
    cases = RobotTableIIICases(name)
    assert [c.name for c in cases][:3] == ["gravel_1", "gravel_2", "gravel_3"] and len(cases) == 12
    assert all(c.scenario.robot == name and c.scenario.duration == 5.0 for c in cases)


@pytest.mark.parametrize("name, terrain", [("b1_z1", "sand"), ("go2_z1", "loose_clay")])
def test_a_unitree_robot_reaches_its_target_within_a_millimetre(name, terrain, example_robot_data):
    """Issue 22's reach target, on its suite's case 1 of the soil: within 1 mm per axis (measured
    0.02-0.1 um: the paper robot's controllers, the gains by the rule), the trunk still (tilt
    under 3 deg) and the feet where they stood to 1 cm (measured: B1 + Z1 0.4 um on sand; the
    21 kg Go2 swinging a 4.5 kg arm slides 6.4 mm on loose clay, the softest soil in shear)."""
    case = {c.name: c for c in RobotTableIIICases(name)}[f"{terrain}_1"]
    r, _ = RunReach(dataclasses.replace(case.scenario, duration=4.0))
    assert r.success and r.failure is None and r.robot == name
    assert max(r.error_abs) <= 1e-3, r.error_abs
    assert r.trunk_tilt_max_deg <= 3.0 and r.foot_slip_max <= 1e-2
    assert r.mpc_fallbacks == 0


def test_another_robots_default_target_is_the_papers_moved_into_its_workspace(example_robot_data):
    t = ScenarioTarget(Scenario(robot="go2_z1"))
    arm = StandingArm(LoadRobotSpec("go2_z1"))
    g = paper.RobotGeometry()
    expected = arm.shoulder + arm.reach / g.arm_reach * (np.array([1.0506, 0.2062, 1.2662]) - g.shoulder_position_standing())
    np.testing.assert_allclose(t, expected, atol=1e-12)


def test_a_model_error_perturbs_the_spec_urdf_by_its_numbers(example_robot_data):
    """The controllers' model of a spec robot under model_error (urdf_text.PerturbUrdf): every link's
    mass within +-5 % (its inertia by the same factor), the trunk's centre of mass within 5 mm per
    axis, every moving joint's origin within +-0.5 %; seeded (the same draw twice, another seed
    another); all zero is the spec's robot to the bit."""
    from locosoil.diagrams.builders.realistic_robot import MakeControllerPlant

    spec = LoadRobotSpec("go2_z1")
    nominal = MakeControllerPlant(robot=spec)
    plants = [MakeControllerPlant(robot=spec, model_error=e) for e in
              ((0, 0.05, 0.005, 0.005), (0, 0.05, 0.005, 0.005), (1, 0.05, 0.005, 0.005), (0, 0.0, 0.0, 0.0))]
    ctx = nominal.CreateDefaultContext()

    def bodies(plant):
        c = plant.CreateDefaultContext()
        return {plant.get_body(i).name(): (plant.get_body(i).get_mass(c), plant.get_body(i).CalcCenterOfMassInBodyFrame(c))
                for i in plant.GetBodyIndices(plant.GetModelInstanceByName("go2_description"))
                if plant.get_body(i).get_mass(c) > 0}

    nom = bodies(nominal)
    a, b, c, zero = (bodies(p) for p in plants)
    for name, (m, com) in nom.items():
        assert abs(a[name][0] / m - 1.0) <= 0.05 + 1e-12 and a[name][0] == b[name][0]
        assert zero[name][0] == m and np.array_equal(zero[name][1], com)
    assert any(a[n][0] != c[n][0] for n in nom)
    shift = a[spec.floating_body][1] - nom[spec.floating_body][1]
    assert np.abs(shift).max() <= 0.005 + 1e-12 and np.abs(shift).max() > 0.0
    for joint in spec.leg_joints():
        j0, j1 = nominal.GetJointByName(joint), plants[0].GetJointByName(joint)
        p0 = j0.frame_on_parent().GetFixedPoseInBodyFrame().translation()
        p1 = j1.frame_on_parent().GetFixedPoseInBodyFrame().translation()
        if np.linalg.norm(p0) > 0:
            k = np.linalg.norm(p1) / np.linalg.norm(p0)
            assert abs(k - 1.0) <= 0.005 + 1e-12
    from locosoil.diagrams.scenario.robot import RobotArm

    # The workspace the controllers check and plan in (a reach's target, a fetch's stance) is theirs.
    assert not np.array_equal(RobotArm(spec, (0, 0.05, 0.005, 0.005)).shoulder, RobotArm(spec).shoulder)
    total = plants[0].CalcTotalMass(plants[0].CreateDefaultContext())
    assert total != nominal.CalcTotalMass(ctx) and abs(total / nominal.CalcTotalMass(ctx) - 1.0) <= 0.05


@pytest.mark.parametrize("robot", ["b1_z1", "go2_z1"])
def test_another_robots_realistic_reach_is_within_5_mm(robot, example_robot_data):
    """The issue's `--realism realistic` target on the robot's default reach (the paper's sand
    target 1 moved into its arm's workspace), seed 0. Measured: B1 + Z1 2.79 / 0.83 / 2.24 mm, Go2
    + Z1 2.78 / 0.74 / 2.18 mm: the camera's seeded hand-eye error (2.33 / 0.91 / 2.28 mm for seed
    0), which no servo on the image can see; every axis within the issue's 5 mm."""
    from locosoil.diagrams.scenario.realism import RealismPreset

    r, _ = RunReach(Scenario(robot=robot, duration=5.0, realism=RealismPreset("realistic")))
    assert r.success, r.failure
    assert max(r.error_abs) <= 5e-3
