"""The arm as a serial chain (systems/multibody/serial_arm.py) against Drake's own kinematics, on
the paper's robot and on the two Unitree robots (the Z1 welded on the Go2's trunk, the B1's in
one URDF, a gripper frame offset from its body): the end effector's pose, spatial velocity and
the arm's world Jacobian at random states to 1e-12 (the same arithmetic up to rounding), and the
1 kHz gripper impedance's torque from it against the plant path (`TorqueFromPlant`), position
and whole pose."""

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from locosoil.models.robots.loader import StandingPlant
from locosoil.models.robots.robot import END_EFFECTOR, N_LEG_ACTUATORS, arm_joint_indices, floating_body
from locosoil.models.robots.spec import LoadRobotSpec
from locosoil.systems.control.arm_impedance import ArmImpedance
from locosoil.systems.multibody.serial_arm import SerialArmChain, arm_kinematics


def _random_state(plant, ctx, rng):
    nq, nv = plant.num_positions(), plant.num_velocities()
    x = plant.GetPositionsAndVelocities(ctx).copy()
    quat = rng.normal(size=4)
    x[0:4] = quat / np.linalg.norm(quat)
    x[4:7] = rng.normal(size=3)
    x[7:nq] += 0.4 * rng.normal(size=nq - 7)
    x[nq:] = rng.normal(size=nv)
    return x


@pytest.mark.parametrize("robot", ["paper", "b1_z1", "go2_z1"])
def test_the_arm_chain_is_drakes_kinematics(robot, request):
    if robot != "paper":
        request.getfixturevalue("example_robot_data")  # the `robots` extra (conftest: skip or fail)
    plant, ctx, _ = StandingPlant(LoadRobotSpec(robot))
    frame = plant.GetFrameByName(END_EFFECTOR)
    names = [plant.get_joint_actuator(a).joint().name() for a in plant.GetJointActuatorIndices()][N_LEG_ACTUATORS:]
    chain, qi, vi = SerialArmChain(plant, floating_body(plant), names, frame)
    np.testing.assert_array_equal(vi, arm_joint_indices(plant)[1])
    nq, world = plant.num_positions(), plant.world_frame()
    rng = np.random.default_rng(7)
    R, p, V, J = np.zeros((3, 3)), np.zeros(3), np.zeros(6), np.zeros((6, len(vi)))
    for _ in range(5):
        x = _random_state(plant, ctx, rng)
        plant.SetPositionsAndVelocities(ctx, x)
        arm_kinematics(x, nq, chain, qi, vi, R, p, V, J)
        X_WE = frame.CalcPoseInWorld(ctx)
        np.testing.assert_allclose(R, X_WE.rotation().matrix(), atol=1e-12)
        np.testing.assert_allclose(p, X_WE.translation(), atol=1e-12)
        Js = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV, frame, np.zeros(3), world, world)
        np.testing.assert_allclose(V, np.r_[Js[3:6], Js[0:3]] @ x[nq:], atol=1e-12)
        np.testing.assert_allclose(J, np.r_[Js[3:6], Js[0:3]][:, vi], atol=1e-12)
    with pytest.raises(ValueError, match="moves at"):  # a chain that skips a joint on the path
        SerialArmChain(plant, floating_body(plant), names[:-1], frame)


@pytest.mark.parametrize("pose", [False, True])
def test_the_impedance_torque_is_the_plant_paths(pose):
    plant, ctx, _ = StandingPlant(LoadRobotSpec("paper"))
    imp = ArmImpedance(plant, pose=pose)
    rng = np.random.default_rng(3)
    for _ in range(5):
        x = _random_state(plant, ctx, rng)
        target = (rng.normal(size=3), rng.normal(size=3)) + ((_rotation(rng), rng.normal(size=3)) if pose else ())
        np.testing.assert_allclose(imp.Torque(x, *target), imp.TorqueFromPlant(x, *target), rtol=1e-10, atol=1e-9)


def _rotation(rng):
    q = rng.normal(size=4)
    w, a, b, c = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (b * b + c * c), 2 * (a * b - w * c), 2 * (a * c + w * b)],
                     [2 * (a * b + w * c), 1 - 2 * (a * a + c * c), 2 * (b * c - w * a)],
                     [2 * (a * c - w * b), 2 * (b * c + w * a), 1 - 2 * (a * a + b * b)]])
