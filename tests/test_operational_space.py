"""The OSF model (eqs. 5-10) against independent computations and the plant's own dynamics."""

import numpy as np
import pytest

from locosoil.models.robots.robot import END_EFFECTOR
from locosoil.systems.multibody.operational_space import TASK_FRAMES, CalcOperationalSpaceModel


def _random_state(plant, rng):
    ctx = plant.CreateDefaultContext()
    q = plant.GetPositions(ctx)
    q[7:] += rng.uniform(-0.3, 0.3, size=len(q) - 7)
    quat = np.array([1.0, *rng.uniform(-0.1, 0.1, 3)])
    q[0:4] = quat / np.linalg.norm(quat)
    plant.SetPositions(ctx, q)
    plant.SetVelocities(ctx, rng.uniform(-1.0, 1.0, plant.num_velocities()))
    return ctx


@pytest.mark.parametrize("seed", range(3))
def test_identities(robot_plant, seed):
    rng = np.random.default_rng(seed)
    ctx = _random_state(robot_plant, rng)
    osf = CalcOperationalSpaceModel(robot_plant, ctx)
    Minv = np.linalg.inv(osf.M)
    for name in TASK_FRAMES:
        t = osf.task(name)
        # Lambda symmetric positive definite.
        np.testing.assert_allclose(t.Lambda, t.Lambda.T, atol=1e-9)
        assert np.all(np.linalg.eigvalsh(t.Lambda) > 0)
        # Jbar J^dagger = I (J^dagger is a right inverse, eq. 10).
        np.testing.assert_allclose(t.Jbar @ t.J_dagger, np.eye(3), atol=1e-9)
        # Independently: Lambda^-1 = J M^-1 S^T Mbar S M^-1 J^T (eqs. 6, 7, 10 expanded).
        S = osf.S
        Mbar = np.linalg.inv(S @ Minv @ S.T)
        Linv = t.J @ Minv @ S.T @ Mbar @ S @ Minv @ t.J.T
        np.testing.assert_allclose(np.linalg.inv(t.Lambda), Linv, rtol=1e-9, atol=1e-12)


def test_fixed_base_lambda_is_J_Minv_JT_inverse(robot_plant, rng):
    """With the trunk held (free = selection = the arm's joints), Lambda = (J M^-1 J^T)^-1."""
    ctx = _random_state(robot_plant, rng)
    arm = np.arange(18, 24)
    osf = CalcOperationalSpaceModel(robot_plant, ctx, frames=(END_EFFECTOR,), selection=arm, free=arm)
    t = osf.task(END_EFFECTOR)
    M = robot_plant.CalcMassMatrix(ctx)[np.ix_(arm, arm)]
    J = t.J
    np.testing.assert_allclose(t.Lambda, np.linalg.inv(J @ np.linalg.solve(M, J.T)), rtol=1e-9)


@pytest.mark.parametrize("seed", range(4))
def test_eq_9_reproduces_the_forward_dynamics(robot_plant, seed):
    """Lambda xdd + mu + p = J^dagger^T tau with xdd from the plant's own forward dynamics, at a
    random state and random torques, to 1e-8."""
    rng = np.random.default_rng(100 + seed)
    ctx = _random_state(robot_plant, rng)
    tau = rng.uniform(-50, 50, robot_plant.num_actuators())
    M = robot_plant.CalcMassMatrix(ctx)
    vdot = np.linalg.solve(
        M, robot_plant.MakeActuationMatrix() @ tau + robot_plant.CalcGravityGeneralizedForces(ctx)
        - robot_plant.CalcBiasTerm(ctx))
    osf = CalcOperationalSpaceModel(robot_plant, ctx)
    for name in TASK_FRAMES:
        t = osf.task(name)
        xdd = t.J @ vdot + t.Jdot_v
        lhs = t.Lambda @ xdd + t.mu + t.p
        rhs = t.J_dagger.T @ tau
        np.testing.assert_allclose(lhs, rhs, atol=1e-8 * max(1.0, np.abs(rhs).max()))


@pytest.mark.parametrize("seed", range(2))
def test_a_pose_task_is_the_position_task_with_the_rotation_below(robot_plant, seed):
    """The gripper's 6-D pose task (`spatial`): its first three rows are the position task's, its
    angular velocity is the orientation's rate (finite difference of R_WE, 1e-6), and eq. 9 holds
    on all six rows, floating base and fixed (the arm alone), against the plant's forward dynamics."""
    from pydrake.math import RotationMatrix

    rng = np.random.default_rng(200 + seed)
    ctx = _random_state(robot_plant, rng)
    arm = np.arange(18, 24)
    pos = CalcOperationalSpaceModel(robot_plant, ctx, frames=(END_EFFECTOR,)).task(END_EFFECTOR)
    pose = CalcOperationalSpaceModel(robot_plant, ctx, frames=(END_EFFECTOR,), spatial=(END_EFFECTOR,)).task(END_EFFECTOR)
    assert pose.spatial and pose.Lambda.shape == (6, 6) and np.all(np.linalg.eigvalsh(pose.Lambda) > 0)
    np.testing.assert_allclose(pose.J[0:3], pos.J, atol=1e-12)
    np.testing.assert_allclose(pose.p_W, pos.p_W, atol=1e-12)
    dt = 1e-6
    q = robot_plant.GetPositions(ctx)
    v = robot_plant.GetVelocities(ctx)
    later = robot_plant.CreateDefaultContext()
    robot_plant.SetPositions(later, q + dt * robot_plant.MapVelocityToQDot(ctx, v))
    R1 = robot_plant.GetFrameByName(END_EFFECTOR).CalcPoseInWorld(later).rotation()
    w = RotationMatrix(R1.matrix() @ pose.R_W.T).ToAngleAxis()
    np.testing.assert_allclose(w.axis() * w.angle() / dt, pose.w_W, atol=1e-6 * max(1.0, np.abs(pose.w_W).max()))
    tau = rng.uniform(-50, 50, robot_plant.num_actuators())
    vdot = np.linalg.solve(robot_plant.CalcMassMatrix(ctx), robot_plant.MakeActuationMatrix() @ tau
                           + robot_plant.CalcGravityGeneralizedForces(ctx) - robot_plant.CalcBiasTerm(ctx))
    for free in (None, arm):
        t = CalcOperationalSpaceModel(robot_plant, ctx, frames=(END_EFFECTOR,), selection=free, free=free,
                                      spatial=(END_EFFECTOR,)).task(END_EFFECTOR)
        if free is None:
            lhs, rhs = t.Lambda @ (t.J @ vdot + t.Jdot_v) + t.mu + t.p, t.J_dagger.T @ tau
        else:  # the trunk and legs held: the arm's own dynamics, M_aa qdd_a = tau_a + tau_g,a - C_a
            M = robot_plant.CalcMassMatrix(ctx)[np.ix_(arm, arm)]
            rhs_a = (tau[12:18] + robot_plant.CalcGravityGeneralizedForces(ctx)[arm]
                     - robot_plant.CalcBiasTerm(ctx)[arm])
            lhs, rhs = t.Lambda @ (t.J @ np.linalg.solve(M, rhs_a) + t.Jdot_v) + t.mu + t.p, t.J_dagger.T @ tau[12:18]
        np.testing.assert_allclose(lhs, rhs, atol=1e-8 * max(1.0, np.abs(rhs).max()))
