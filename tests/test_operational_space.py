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
