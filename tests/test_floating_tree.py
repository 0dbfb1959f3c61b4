"""The compiled floating tree (systems/multibody/floating_tree.py) against Drake on the paper's
robot, the B1 + Z1 and the Go2 + Z1: the mass matrix, the bias C(q, v) v - tau_g, the feet's
Jacobians and the soil's mobility terms, to 1e-12 of each one's scale (the same rigid-body
algorithms in another order: measured 1e-14..1e-13), at random states (a random unit quaternion,
joints within +-0.5 rad of standing, velocities of 1 rad/s and 1 m/s rms)."""

import numpy as np
import pytest

from locosoil.diagrams.builders.station import MakeStation
from locosoil.diagrams.scenario.schema import Scenario
from locosoil.models.robots.spec import LoadRobotSpec
from locosoil.systems.multibody import floating_tree as ft
from locosoil.systems.multibody import tree_model
from locosoil.systems.soil.soil_reference import feet_jacobian, feet_mobility

ROBOTS = ("paper", "b1_z1", "go2_z1")


def _station(robot):
    station, _ = MakeStation(Scenario(robot=robot, terrain="sand"), robot=None if robot == "paper" else LoadRobotSpec(robot))
    return station.GetSubsystemByName("plant"), station.GetSubsystemByName("soil")


def _random_state(plant, rng):
    x = plant.GetPositionsAndVelocities(plant.CreateDefaultContext())
    quat = rng.normal(size=4)
    x[0:4] = quat / np.linalg.norm(quat)
    x[4:7] = rng.normal(size=3)
    nq = plant.num_positions()
    x[7:nq] += rng.uniform(-0.5, 0.5, size=nq - 7)
    x[nq:] = rng.normal(size=plant.num_velocities())
    return x


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_compiled_tree_matches_drake_to_1e_12(robot, rng):
    plant, soil = _station(robot)
    tree, parent, kind, qi, vi, bodies = tree_model.TreeArrays(plant)
    rows, points = tree_model.FootPoints(plant, soil._feet, bodies)
    gravity = np.array(plant.gravity_field().gravity_vector(), float)
    nq, nv = plant.num_positions(), plant.num_velocities()
    B = plant.MakeActuationMatrix()
    ctx = plant.CreateDefaultContext()
    nb = tree.shape[0]
    for _ in range(10):
        x = _random_state(plant, rng)
        plant.SetPositionsAndVelocities(ctx, x)
        M, bias = np.empty((nv, nv)), np.empty(nv)
        R, p, V, S, inertia = np.empty((nb, 3, 3)), np.empty((nb, 3)), np.empty((nb, 6)), np.empty((nb, 6)), np.empty((nb, 6, 6))
        ft.mass_matrix_and_bias(x, nq, nv, tree, parent, kind, qi, vi, gravity, M, bias, R, p, V, S, inertia)
        M_d = plant.CalcMassMatrix(ctx)
        bias_d = plant.CalcBiasTerm(ctx) - plant.CalcGravityGeneralizedForces(ctx)
        np.testing.assert_allclose(M, M_d, rtol=0, atol=1e-12 * np.abs(M_d).max())
        np.testing.assert_allclose(bias, bias_d, rtol=0, atol=1e-12 * np.abs(bias_d).max())
        J = np.empty((3 * len(rows), nv))
        ft.points_jacobian(parent, kind, vi, p, S, rows, points, R, J)
        J_d = feet_jacobian(plant, ctx, soil._feet)
        np.testing.assert_allclose(J, J_d, rtol=0, atol=1e-12 * np.abs(J_d).max())
        out = np.empty(1 + 144 + 12 * B.shape[1] + 12)
        ft.feet_mobility_terms(x, nq, nv, tree, parent, kind, qi, vi, gravity, rows, points, B, out)
        ref = feet_mobility(plant, plant.CreateDefaultContext(), soil._feet, B, x)
        for part in (slice(1, 145), slice(145, 145 + 12 * B.shape[1]), slice(145 + 12 * B.shape[1], None)):
            np.testing.assert_allclose(out[part], ref[part], rtol=0, atol=1e-12 * np.abs(ref[part]).max())
