"""The gripper's whole pose (issue 22, point 5): the arm MPC's 6-D task (position and orientation)
in the reach and the fetch, its model's joint damping, and bad orientations. Holding it while the
base walks is the loco suite's hold and carry (tests/test_loco_suite.py: its goldens and the
issue's 3 deg)."""

import numpy as np
import pytest

from locosoil.diagrams.builders.closed_loop import RunReach
from locosoil.diagrams.cli.main import main
from locosoil.diagrams.scenario.schema import Scenario
from locosoil.systems.control.arm_motion_mpc import ArmDoubleIntegrator, quaternion_rotation, rotation_vector

STANDING_RPY = [180.0, 42.4901, 180.0]  # deg, the paper robot's gripper standing (roll 180 = pitch 137.5)


def test_rotation_vector_and_quaternion_round_trip(rng):
    from pydrake.common.eigen_geometry import AngleAxis
    from pydrake.math import RotationMatrix

    for _ in range(20):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = rng.uniform(0.0, 3.0)
        R = RotationMatrix(AngleAxis(angle, axis))
        np.testing.assert_allclose(rotation_vector(R.matrix()), angle * axis, atol=1e-12)
        np.testing.assert_allclose(quaternion_rotation(2.0 * R.ToQuaternion().wxyz()), R.matrix(), atol=1e-12)


def test_the_damped_model_is_the_closed_form_first_order_lag():
    """One axis of the pose model with damping c (1/s): velocity after a hold T under a constant
    input u is u (1 - e^{-c T}) / c, position u (T - (1 - e^{-c T}) / c) / c (closed form, 1e-12)."""
    c, T, lam_inv = 625.0, 0.02, 1250.0  # the paper wrist's 0.5 N m s/rad on 8e-4 kg m^2
    A, B, _ = ArmDoubleIntegrator(np.eye(1) * lam_inv, T, damping=np.eye(1) * c)
    g = (1.0 - np.exp(-c * T)) / c
    np.testing.assert_allclose(B[:, 0], [lam_inv * (T - g) / c, lam_inv * g], rtol=1e-12)
    np.testing.assert_allclose(A, [[1.0, g], [0.0, np.exp(-c * T)]], rtol=1e-12, atol=1e-15)
    A0, B0, _ = ArmDoubleIntegrator(np.eye(1) * lam_inv, T)  # undamped: the double integrator
    np.testing.assert_allclose(B0[:, 0], [lam_inv * T * T / 2, lam_inv * T], rtol=1e-12)


@pytest.mark.parametrize("rpy", [STANDING_RPY, [160.0, 30.0, 170.0]])
def test_a_reach_turns_the_gripper_to_its_target_orientation(rpy):
    """The paper's sand target 1 with the gripper held at its standing orientation, and turned
    20.4 deg from it. Measured: every axis within 6e-6 mm and the orientation within 0.0009 deg
    (mean over the last 0.5 s); the bounds (1e-3 mm, 0.01 deg) leave two orders for the machine's
    arithmetic. Without the joints' damping in the MPC's model the gripper turned 5 deg during the
    reach and was still 0.5 deg off at 5 s."""
    r, logs = RunReach(Scenario(duration=5.0, target_rpy=rpy))
    assert r.success, r.failure
    assert max(r.error_abs) <= 1e-6 and r.orientation_error_deg <= 0.01
    assert r.target_rpy == rpy
    assert np.degrees(logs.ee_rotation_error[logs.times >= 1.5]).max() <= 0.1  # the approach's end, on


@pytest.mark.parametrize("text, field", [("{target_rpy: [1.0, 2.0]}", "target_rpy"),
                                         ("{target_rpy: [0.0, 400.0, 0.0]}", "target_rpy")])
def test_a_bad_orientation_is_one_line(text, field, capsys):
    assert main(["reach", "--scenario-text", text]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0] and "allowed" in err[0]


def test_another_robots_reach_holds_its_gripper_pose(example_robot_data):
    """The B1 + Z1's default reach with its gripper at its standing orientation ([0, 17.19, 0] deg,
    `locosoil robots`): the Z1's end-effector point sits 0.1 m out of its wrist, so the wrist's
    joints move the point too and the 6-D task takes all six. Measured: 1.1e-4 mm per axis at
    most, 0.008 deg (1.86 deg at most on the way); bounds 1e-3 mm and 0.05 deg."""
    from locosoil.diagrams.scenario.robot import RobotGripperRpy
    from locosoil.models.robots.spec import LoadRobotSpec

    rpy = RobotGripperRpy(LoadRobotSpec("b1_z1"))
    assert rpy == pytest.approx([0.0, 17.1887, 0.0], abs=1e-4)
    r, _ = RunReach(Scenario(robot="b1_z1", duration=5.0, target_rpy=rpy))
    assert r.success, r.failure
    assert max(r.error_abs) <= 1e-6 and r.orientation_error_deg <= 0.05


def test_an_unreachable_orientation_is_one_line(capsys, example_robot_data):
    """The Go2 + Z1's gripper pointed backwards at its default target: no arm pose within the Z1's
    joint limits (Drake's InverseKinematics with an orientation constraint, 8 seeds) turns it so."""
    assert main(["reach", "--robot", "go2_z1", "--target-rpy", "0", "-90", "180"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("locosoil: error: target_rpy = [0.0, -90.0, 180.0] is unreachable")


def test_a_fetch_turns_the_gripper_back_to_its_world_orientation():
    """The fetch across loose clay's boundary target [2.6, 0.6, 1.1] m: the base turns 13 deg to
    face it and walks 1.7 m carrying the gripper; the reach then turns it to target_rpy (the
    standing orientation, in world). Measured: 1e-4 mm per axis, 0.013 deg; bounds 1e-3 mm and
    0.1 deg (ten times)."""
    from locosoil.diagrams.builders.fetch import PlanFetch, RunFetch
    from locosoil.diagrams.builders.closed_loop import ScenarioOrientation

    s = Scenario(terrain="sand", target_rpy=STANDING_RPY)
    plan = PlanFetch([2.6, 0.6, 1.1], R_WT=ScenarioOrientation(s, check=False))
    assert abs(plan.turn) > 0.2
    r, _ = RunFetch(s, plan)
    assert r.success, r.failure
    assert max(r.error_abs) <= 1e-6 and r.orientation_error_deg <= 0.1


def test_a_held_pose_is_measured_from_its_target_orientation():
    """The walk's gripper rotation (ee_orientation_deviation_max_deg) with target_rpy is measured
    from the orientation held, not from where the gripper started: the paper robot standing, its
    gripper 10 deg of yaw from the target, reads 10 deg (1e-9); without a target it reads 0."""
    from pydrake.math import RollPitchYaw

    from locosoil.analysis.outcome.walking_metrics import end_effector_deviation_series
    from locosoil.diagrams.builders.realistic_robot import MakeControllerPlant

    plant = MakeControllerPlant()
    x = np.r_[plant.GetDefaultPositions(), np.zeros(plant.num_velocities())]
    state = np.column_stack([x, x])
    R_ref = RollPitchYaw(np.radians(np.array(STANDING_RPY) + [0.0, 0.0, 10.0])).ToRotationMatrix().matrix()
    for frame in ("world", "trunk"):  # the trunk stands level at the origin: both frames agree
        d, angles = end_effector_deviation_series(plant, state, frame, R_ref)
        assert np.all(d == 0.0) and angles == pytest.approx([10.0, 10.0], abs=1e-9)
        assert np.all(end_effector_deviation_series(plant, state, frame)[1] == 0.0)
