"""The legs as serial chains (systems/multibody/serial_leg.py) against Drake's own kinematics, on
the paper's robot and on the two Unitree robots, whose legs have hip offsets and welded links on
the way: foot positions, velocities and J^T f to 1e-12 at random states (the same arithmetic up to
rounding: the errors measured are 2e-16 to 7e-16); and the legs' rows of the inverse dynamics
(systems/multibody/leg_dynamics.py) against Drake's mass matrix, bias and gravity terms."""

import hashlib
import importlib.util
from pathlib import Path

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from locosoil.models.robots.loader import StandingPlant
from locosoil.models.robots.spec import LoadRobotSpec
from locosoil.systems.multibody import serial_leg
from locosoil.systems.multibody.serial_leg import (
    FlushStaleCallers, FIRST_ORIGIN, RobotLegs, SerialChainArrays, SerialLegChain, serial_foot_kinematics,
    serial_generalized_force, serial_leg_jacobians_world)


def _legs(plant, spec):
    floating = plant.GetBodyByName(spec.floating_body)
    return [(floating, s.joints, plant.GetBodyByName(s.foot.body), s.foot.offset, s.foot.radius)
            for s in spec.legs.by_name().values()]


def _check(plant, ctx, legs, rng, states=5):
    chain, qi, vi = SerialChainArrays(plant, legs)
    nq, nv = plant.num_positions(), plant.num_velocities()
    world = plant.world_frame()
    for _ in range(states):
        x = plant.GetPositionsAndVelocities(ctx).copy()
        quat = rng.normal(size=4)
        x[0:4] = quat / np.linalg.norm(quat)
        x[4:7] = rng.normal(size=3)
        x[7:nq] += 0.4 * rng.normal(size=nq - 7)
        x[nq:] = rng.normal(size=nv)
        plant.SetPositionsAndVelocities(ctx, x)
        out = np.zeros((len(legs), 9))
        R = serial_foot_kinematics(x, nq, chain, qi, vi, out)
        np.testing.assert_allclose(R, legs[0][0].EvalPoseInWorld(ctx).rotation().matrix(), atol=1e-12)  # R_WB
        f = rng.normal(size=(len(legs), 3)) * 100.0
        J_world = np.zeros((len(legs), 3, 3))
        serial_leg_jacobians_world(x, chain, qi, R, J_world)
        tau_drake = np.zeros(nv)
        for i, (_, _, body, offset, *radius) in enumerate(legs):
            p = np.asarray(offset, float)
            p_W = plant.CalcPointsPositions(ctx, body.body_frame(), p, world)[:, 0]
            J = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, body.body_frame(), p, world, world)
            # The foot's lowest point (its sphere's centre less the radius), the centre's velocity.
            np.testing.assert_allclose(out[i, 3:6], p_W - [0.0, 0.0, radius[0] if radius else 0.0], atol=1e-12)
            np.testing.assert_allclose(out[i, 6:9], J @ x[nq:], atol=1e-12)
            np.testing.assert_allclose(J_world[i], J[:, vi[i]], atol=1e-12)  # the leg's columns, world axes
            hip = legs[i][0].EvalPoseInWorld(ctx).multiply(chain[i, FIRST_ORIGIN])  # the first joint's origin
            joint = plant.get_joint(plant.GetJointByName(legs[i][1][0]).index())
            np.testing.assert_allclose(hip, joint.frame_on_child().CalcPoseInWorld(ctx).translation(), atol=1e-12)
            tau_drake += J.T @ f[i]
        out[:, 0:3] = f
        tau = np.zeros(nv)
        serial_generalized_force(x, nq, chain, qi, vi, R, out, tau)
        np.testing.assert_allclose(tau, tau_drake, atol=1e-10)  # N m: forces of ~100 N, at the centres


def _check_dynamics(plant, ctx, legs, rng, states=5):
    """The compiled leg rows of M v_dot + C v - tau_g + D v at random states and accelerations
    against Drake's CalcMassMatrix (reflected inertias included), CalcBiasTerm,
    CalcGravityGeneralizedForces and the joints' damping, to 1e-9 of the largest (the same
    physics, another order of the sums); the other rows are left untouched."""
    from pydrake.multibody.tree import JointIndex
    from locosoil.systems.multibody.leg_dynamics import LegInertias, leg_inverse_dynamics

    chain, qi, vi = SerialChainArrays(plant, legs)
    inertia, terms = LegInertias(plant, legs)
    gravity = np.array(plant.gravity_field().gravity_vector())
    nq, nv = plant.num_positions(), plant.num_velocities()
    for _ in range(states):
        x = plant.GetPositionsAndVelocities(ctx).copy()
        quat = rng.normal(size=4)
        x[0:4] = quat / np.linalg.norm(quat)
        x[7:nq] += 0.4 * rng.normal(size=nq - 7)
        x[nq:] = 2.0 * rng.normal(size=nv)
        vdot = 20.0 * rng.normal(size=nv)
        plant.SetPositionsAndVelocities(ctx, x)
        ref = plant.CalcMassMatrix(ctx) @ vdot + plant.CalcBiasTerm(ctx) - plant.CalcGravityGeneralizedForces(ctx)
        for j in range(plant.num_joints()):
            joint = plant.get_joint(JointIndex(j))
            if joint.num_velocities() == 1:
                ref[joint.velocity_start()] += joint.GetDampingVector(ctx)[0] * x[nq + joint.velocity_start()]
        rhs = np.full(nv, 7.0)
        leg_inverse_dynamics(x, vdot, nq, chain, qi, vi, inertia, terms, gravity, rhs)
        rows = vi.ravel()
        np.testing.assert_allclose(rhs[rows], ref[rows], rtol=0, atol=1e-9 * np.abs(ref[rows]).max())
        assert np.all(np.delete(rhs, rows) == 7.0)


def test_the_paper_robots_legs_match_drake(robot_plant, rng):
    _check(robot_plant, robot_plant.CreateDefaultContext(), RobotLegs(robot_plant), rng)
    _check_dynamics(robot_plant, robot_plant.CreateDefaultContext(), RobotLegs(robot_plant), rng)


def _paper_plant(rotors=False, toe=False):
    """A fresh paper robot (its hip links are massless): with rotors (rotor inertia and gear ratio
    on every leg actuator, damping on every leg joint) or a toe on a revolute joint below one foot."""
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import RevoluteJoint, SpatialInertia

    from locosoil.models.robots.robot import LEG_NAMES, AddRobot, foot_frame_name

    plant = MultibodyPlant(0.0005)
    AddRobot(plant)
    if rotors:
        for k, a in enumerate(plant.GetJointActuatorIndices()[:12]):
            actuator = plant.get_joint_actuator(a)
            actuator.set_default_rotor_inertia(1e-4 * (1 + k % 3))
            actuator.set_default_gear_ratio(6.0 + k % 3)
            actuator.joint().set_default_damping(0.3 + 0.1 * (k % 3))
    if toe:
        foot = plant.GetFrameByName(foot_frame_name(LEG_NAMES[0])).body()
        body = plant.AddRigidBody("toe", foot.model_instance(), SpatialInertia.SolidSphereWithMass(0.5, 0.02))
        plant.AddJoint(RevoluteJoint("toe_joint", foot.body_frame(), body.body_frame(), [0.0, 1.0, 0.0]))
    plant.Finalize()
    return plant


def test_the_paper_robots_leg_dynamics_with_rotors_and_damping_match_drake(rng):
    plant = _paper_plant(rotors=True)
    _check_dynamics(plant, plant.CreateDefaultContext(), RobotLegs(plant), rng)


def test_a_leg_link_with_a_moving_side_branch_is_refused():
    """A toe on a joint below a foot: the chain's rows would leave its motion out (measured 0.16-0.95
    N m off); refused, naming the joint."""
    from locosoil.systems.multibody.leg_dynamics import LegInertias

    plant = _paper_plant(toe=True)
    with pytest.raises(ValueError, match=r"carries the moving joint\(s\) \['toe_joint'\]"):
        LegInertias(plant, RobotLegs(plant))


@pytest.mark.parametrize("name", ["b1_z1", "go2_z1"])
def test_a_unitree_robots_legs_match_drake(name, rng, example_robot_data):
    spec = LoadRobotSpec(name)
    plant, ctx, _ = StandingPlant(spec)
    _check(plant, ctx, _legs(plant, spec), rng)
    _check_dynamics(plant, ctx, _legs(plant, spec), rng)


def test_a_leg_named_with_the_wrong_joints_is_refused(robot_plant):
    (trunk, joints, foot, offset, _), *_ = RobotLegs(robot_plant)
    with pytest.raises(ValueError, match=r"moves at \['front_left_hip_roll', 'front_left_hip_pitch', "
                                         r"'front_left_knee'\], not at the leg's joints"):
        SerialLegChain(robot_plant, trunk, [joints[0], joints[2], joints[1]], foot, offset)
    with pytest.raises(ValueError, match="is not below"):
        SerialLegChain(robot_plant, trunk, joints, robot_plant.world_body(), offset)
    with pytest.raises(ValueError, match=r"front_left_shank is not the plant's free base at q\[0:7\]"):
        SerialLegChain(robot_plant, foot, joints, trunk, offset)


@pytest.mark.skipif(importlib.util.find_spec("numba") is None, reason="without numba nothing is cached")
def test_a_changed_serial_leg_empties_its_callers_cache():
    """numba would keep soil_step compiled against the old kinematics (its cache sees its own file
    only): a stamp that does not match serial_leg.py's digest empties the cache and is rewritten."""
    from locosoil.systems.soil.soil_kernel import soil_step

    folder = Path(soil_step._cache.cache_path)
    stamp = folder / "soil_step.serial_leg.sha256"
    stamp.write_text("compiled against another serial_leg.py")
    FlushStaleCallers(soil_step)
    assert stamp.read_text() == hashlib.sha256(Path(serial_leg.__file__).read_bytes()).hexdigest()
    assert soil_step._cache._cache_file._load_index() == {}  # no compiled overload kept: it recompiles
