"""Under the realistic preset no controller, planner or estimator reads the truth (STYLE.md, "What
a robot may know"): the diagram's connections are walked, and every input fed from the station
(the plant's state, its bodies' motion, the soil's contact state) must belong to a sensor or to the
hardware between the plant and the controllers."""

import pytest

# The systems that may read the truth: the robot's sensors and hardware, and the loggers (analysis).
SENSORS = {"joint_encoders", "accelerometer", "gyroscope", "imu_noise", "gripper_camera", "actuators", "terrain_range"}
# One input reads the truth once: the EKF's `state`, at initialization only, to draw its start
# pose around the truth (systems.sensing.trunk_state_estimator: 5 mm, 0.2 / 0.5 deg).
INITIALIZATION_ONLY = {("state_estimator", "state")}
# The scene's truths a controller must never read; and the scene's own instruments (the true
# gripper point, for the logs), which may read them if they feed nothing but loggers.
TRUTH_SOURCES = {"station", "fetch_target"}
INSTRUMENTS = {"end_effector_position"}


def _leaks(diagram):
    leaks = []
    for (sys_in, port_in), (sys_out, port_out) in diagram.connection_map().items():
        src, dst = sys_out.get_name(), sys_in.get_name()
        dst_port = sys_in.get_input_port(port_in).get_name()
        if src in INSTRUMENTS and not dst.endswith("_logger"):
            leaks.append(f"{src} -> {dst}.{dst_port} (an instrument of the truth feeds a system)")
        if src not in TRUTH_SOURCES or dst in SENSORS | INSTRUMENTS or dst.endswith("_logger"):
            continue
        if (dst, dst_port) in INITIALIZATION_ONLY:
            continue
        leaks.append(f"{src}.{sys_out.get_output_port(port_out).get_name()} -> {dst}.{dst_port}")
    return leaks


def _realistic(**fields):
    from locosoil.diagrams.scenario.realism import RealismPreset
    from locosoil.diagrams.scenario.schema import Scenario

    return Scenario(realism=RealismPreset("realistic"), **fields)


def test_the_realistic_walking_loop_reads_only_its_sensors():
    from locosoil.diagrams.builders.walking import MakeWalkingLoop, WalkPlan

    walk, total = WalkPlan("trot", 0.5, duration=2.0)
    diagram = MakeWalkingLoop(_realistic(duration=total), walk)[0]
    assert _leaks(diagram) == []
    names = {(s.get_name()) for s in diagram.GetSystems()}
    assert {"soil_estimator", "state_estimator", "leg_force_mpc", "swing_leg_controller"} <= names


def test_the_realistic_fetch_reads_only_its_sensors():
    """The fetch's target reaches the camera (the scene it images), never the controllers."""
    from locosoil.diagrams.builders.fetch import PlanFetch
    from locosoil.diagrams.builders.walking import MakeWalkingLoop

    plan = PlanFetch([2.0, 0.3, 0.6])
    diagram = MakeWalkingLoop(_realistic(duration=plan.duration), plan.walk)[0]
    assert _leaks(diagram) == []
    assert "gripper_camera" in {s.get_name() for s in diagram.GetSystems()}


def test_the_realistic_reach_loop_reads_only_its_sensors():
    from locosoil.diagrams.builders.closed_loop import MakeClosedLoop

    diagram = MakeClosedLoop(_realistic(terrain="sand", target=[0.95, 0.2, 0.5]))[0]
    assert _leaks(diagram) == []


def test_the_check_sees_a_leak():
    """The ideal preset feeds the controllers the plant's state: the walk finds those edges."""
    from locosoil.diagrams.builders.walking import MakeWalkingLoop, WalkPlan
    from locosoil.diagrams.scenario.schema import Scenario

    walk, total = WalkPlan("trot", 0.5, duration=2.0)
    leaks = _leaks(MakeWalkingLoop(Scenario(duration=total), walk)[0])
    assert "station.state -> leg_force_mpc.state" in leaks and "station.state -> soil_estimator.state" in leaks


@pytest.mark.parametrize("seed", [0, 3])
def test_the_hand_eye_error_and_the_start_pose_are_seeded_draws(seed):
    """The camera's calibration error and the EKF's start error: fixed per seed, of the stated size."""
    import numpy as np

    from locosoil.diagrams.builders.realistic_robot import MakeControllerPlant
    from locosoil.models.robots.robot import RobotGeometry
    from locosoil.systems.sensing.gripper_camera import CameraParams, GripperCamera

    plant = MakeControllerPlant(RobotGeometry())
    a, b = GripperCamera(plant, CameraParams(), seed), GripperCamera(plant, CameraParams(), seed)
    np.testing.assert_array_equal(a.t_c, b.t_c)
    assert 0.0 < np.linalg.norm(a.t_c) < 5 * 0.0015 * np.sqrt(3)
    angle = np.arccos(np.clip((np.trace(a.R_c) - 1.0) / 2.0, -1.0, 1.0))
    assert 0.0 < angle < 5 * 0.0035 * np.sqrt(3)
    q = plant.GetPositions(plant.CreateDefaultContext())
    p_WT = [0.9, 0.1, 0.5]
    seen, true = a.seen_offset(q, p_WT), a.true_offset(q, p_WT)
    assert 1e-4 < np.linalg.norm(seen - true) < 0.02  # the servo cannot remove it


@pytest.mark.parametrize("robot", ["b1_z1", "go2_z1"])
def test_another_robots_realistic_loops_read_only_their_sensors(robot, example_robot_data):
    """The spec robots' realistic reach and walk (issue 22): the same sensors, estimator (on the
    spec's serial leg chains), actuators, camera and model error, and no leak."""
    from locosoil.diagrams.builders.closed_loop import MakeClosedLoop
    from locosoil.diagrams.builders.walking import MakeWalkingLoop, WalkPlan

    assert _leaks(MakeClosedLoop(_realistic(robot=robot))[0]) == []
    walk, total = WalkPlan("trot", 0.4, duration=2.0)
    diagram = MakeWalkingLoop(_realistic(robot=robot, duration=total), walk)[0]
    assert _leaks(diagram) == []
    assert {"state_estimator", "actuators", "joint_encoders"} <= {s.get_name() for s in diagram.GetSystems()}
