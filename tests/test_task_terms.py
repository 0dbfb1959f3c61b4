"""The OSF's terms from the compiled floating tree (systems/multibody/task_terms.py) against
Drake's on the paper's robot, the B1 + Z1 and the Go2 + Z1, at random states (test_floating_tree's):
M, C, G, and per task frame (the four feet and the end effector) its position, orientation,
spatial Jacobian and bias acceleration, each to 1e-12 of its scale (the same rigid-body
algorithms in another order: measured 1e-16..1e-13). And the whole OSF model, with its task
inertias, from either source, to 1e-9 of each term's scale (an inverse of M and of the task-space
inertias lies between: measured 1e-12), or 1e-9 in SI units for a term that vanishes (there both
are round-off, 1e-15)."""

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from locosoil.models.robots.robot import END_EFFECTOR, arm_joint_indices
from locosoil.systems.multibody.operational_space import TASK_FRAMES, CalcOperationalSpaceModel
from locosoil.systems.multibody.task_terms import CompiledTaskTerms, TreeTaskTerms
from tests.test_floating_tree import ROBOTS, _random_state, _station


def _close(a, b, scale=1e-12, floor=1e-300):
    np.testing.assert_allclose(a, b, rtol=0, atol=scale * max(np.abs(b).max(), floor))


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_compiled_task_terms_match_drake_to_1e_12(robot, rng):
    plant = _station(robot)[0]
    terms = TreeTaskTerms(plant, TASK_FRAMES)
    ctx = plant.CreateDefaultContext()
    world, kV = plant.world_frame(), JacobianWrtVariable.kV
    for _ in range(5):
        x = _random_state(plant, rng)
        plant.SetPositionsAndVelocities(ctx, x)
        M, C, G, tasks = terms(x)
        _close(M, plant.CalcMassMatrix(ctx))
        _close(C, plant.CalcBiasTerm(ctx))
        _close(G, -plant.CalcGravityGeneralizedForces(ctx))
        for name, (J, Jdot_v, p_W, R_W) in tasks.items():
            frame = plant.GetFrameByName(name)
            X_WE = frame.CalcPoseInWorld(ctx)
            Js = plant.CalcJacobianSpatialVelocity(ctx, kV, frame, np.zeros(3), world, world)
            A = plant.CalcBiasSpatialAcceleration(ctx, kV, frame, np.zeros(3), world, world)
            _close(J, np.vstack([Js[3:6], Js[0:3]]))
            _close(Jdot_v, np.r_[A.translational(), A.rotational()])
            _close(p_W, X_WE.translation())
            _close(R_W, X_WE.rotation().matrix())


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_osf_model_is_the_same_from_the_compiled_tree(robot, rng):
    plant = _station(robot)[0]
    ctx = plant.CreateDefaultContext()
    arm_v = arm_joint_indices(plant)[1]
    cases = [dict(frames=TASK_FRAMES), dict(frames=TASK_FRAMES[:4], task_inertias=False),
             dict(frames=(END_EFFECTOR,), selection=arm_v, free=arm_v, spatial=(END_EFFECTOR,))]
    for _ in range(3):
        plant.SetPositionsAndVelocities(ctx, _random_state(plant, rng))
        for case, tree_frames in [(c, f) for c in cases for f in (c["frames"], TASK_FRAMES)]:
            ref = CalcOperationalSpaceModel(plant, ctx, **case)  # the tree's frames the model's (the whole
            # model compiled) or more (the tree's terms, the model in numpy)
            got = CalcOperationalSpaceModel(plant, ctx, tree=CompiledTaskTerms(plant, tree_frames), **case)
            for key in ("M", "Minv", "C", "G", "Mbar", "S_dagger", "Cbar", "Gbar"):
                if getattr(ref, key) is not None:
                    _close(getattr(got, key), getattr(ref, key), 1e-9, 1.0)
            for name in case["frames"]:
                a, b = got.task(name), ref.task(name)
                for key in ("p_W", "v_W", "J", "Jdot_v", "Jbar", "Lambda", "J_dagger", "mu", "p", "R_W", "w_W"):
                    if getattr(b, key) is not None:
                        _close(getattr(a, key), getattr(b, key), 1e-9, 1.0)


@pytest.mark.parametrize("stance", [(1, 1, 1, 1), (1, 0, 0, 1), (0, 1, 1, 0), (1, 1, 1, 0), (0, 0, 0, 0)])
def test_the_trunk_response_is_the_contact_consistent_dynamics(stance, rng):
    """LegForceMpc.TrunkResponse (compiled: leg_model.trunk_response) against the KKT system of the
    held feet solved directly, M v_dot - J_c^T F_c = B tau - h, J_c v_dot = -Jdot_c v, with the
    legs' torques tau_leg = -J^T f + h_leg (a swing foot's f zero: the MPC bounds it so, and Psi's
    columns of a swing foot are zero) and the arm's h_arm: the base's [w_dot; v_dot] = Psi f + a0 for random forces, to 1e-9
    of its scale (the two are the same linear algebra in another order)."""
    from locosoil.models.robots.robot import LEG_NAMES, foot_frame_name, leg_velocity_indices
    from locosoil.systems.control.leg_force_mpc import LegForceMpc

    plant = _station("paper")[0]
    ctx = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(ctx, _random_state(plant, rng))
    feet = [foot_frame_name(leg) for leg in LEG_NAMES]
    osf = CalcOperationalSpaceModel(plant, ctx, frames=feet, task_inertias=False)
    tasks = [osf.task(f) for f in feet]
    stance = np.array(stance, bool)
    Psi, a0 = LegForceMpc.TrunkResponse(type("Legs", (), {"_leg_v": leg_velocity_indices(plant)})(), osf, tasks,
                                        stance)
    leg_v, nv, h = leg_velocity_indices(plant), plant.num_velocities(), osf.C + osf.G
    for _ in range(3):
        f = rng.normal(scale=100.0, size=12) * np.repeat(stance, 3)
        gen = np.zeros(nv)  # the joints' torques in v order: -J^T f + h on the legs, h on the arm
        gen[6:] = h[6:]
        for i, t in enumerate(tasks):
            vi = leg_v[3 * i:3 * i + 3]
            gen[vi] -= t.J[:, vi].T @ f[3 * i:3 * i + 3]
        held = [t for t, s in zip(tasks, stance) if s]
        m = 3 * len(held)
        K = np.zeros((nv + m, nv + m))
        K[:nv, :nv] = osf.M
        rhs = np.r_[gen - h, np.zeros(m)]
        if m:
            Jc = np.vstack([t.J for t in held])
            K[:nv, nv:], K[nv:, :nv] = -Jc.T, Jc
            rhs[nv:] = -np.concatenate([t.Jdot_v for t in held])
        vdot = np.linalg.solve(K, rhs)[:nv]
        _close(Psi @ f + a0, vdot[0:6], 1e-9)


@pytest.mark.parametrize("stance", [(1, 1, 1, 1), (1, 1, 1, 0), (1, 0, 0, 1), (0, 0, 0, 0)])
def test_the_least_norm_forces_are_the_pseudo_inverse_s(stance, rng):
    """leg_model.least_norm_forces (the leg MPC's input reference) is pinv(Psi) b, to 1e-9 of its
    scale, whether Psi Psi^T is inverted (three feet or more) or solved by least squares (two)."""
    from locosoil.systems.control.leg_model import least_norm_forces

    Psi = rng.normal(size=(6, 12)) * np.repeat(np.array(stance, float), 3)
    b = rng.normal(size=6)
    u = least_norm_forces(Psi, b, int(sum(stance)))
    _close(u, np.linalg.pinv(Psi, rcond=1e-9) @ b, 1e-9, 1.0)


def test_the_torque_rows_bound_each_leg_s_torque(rng):
    """leg_model.torque_rows: G f <= g on a foot's six rows is -tau_max <= -J^T f - tau_g <= tau_max,
    row by row (the first three rows' slack is the torque's margin to its upper bound, the next
    three's to its lower, to round-off)."""
    from locosoil.systems.control.leg_model import torque_rows

    J, tau_g, tau_max = rng.normal(size=(4, 3, 3)), rng.normal(size=12), rng.uniform(10, 50, size=12)
    G, g, f = np.zeros((40, 12)), np.zeros(40), rng.normal(scale=20.0, size=12)
    torque_rows(J, tau_g, tau_max, G, g)
    for i in range(4):
        tau = -J[i].T @ f[3 * i:3 * i + 3] - tau_g[3 * i:3 * i + 3]
        rows = slice(10 * i + 4, 10 * i + 10)
        slack = g[rows] - G[rows] @ f
        np.testing.assert_allclose(slack, np.r_[tau_max[3 * i:3 * i + 3] - tau, tau_max[3 * i:3 * i + 3] + tau],
                                   atol=1e-12)
        assert not G[10 * i:10 * i + 4].any()  # the pyramid's rows are the caller's


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_end_effector_position_is_drake_s(robot, rng):
    """EndEffectorPosition (the compiled arm chain from the state) against the frame's pose in
    Drake, to 1e-12 m (measured 1e-16)."""
    from locosoil.systems.scene.end_effector_position import EndEffectorPosition

    plant = _station(robot)[0]
    ee, ctx = EndEffectorPosition(plant), plant.CreateDefaultContext()
    for _ in range(3):
        x = _random_state(plant, rng)
        plant.SetPositionsAndVelocities(ctx, x)
        np.testing.assert_allclose(ee.PositionAt(x), plant.GetFrameByName(END_EFFECTOR).CalcPoseInWorld(ctx).translation(),
                                   rtol=0, atol=1e-12)
