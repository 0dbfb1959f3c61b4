"""The Operational Space Formulation of the floating-base robot (Section III-A, eqs. 5-10).

A pure model: from a plant and a context it computes, for a set of task points (the feet and the
end effector),
    M, C (= C(q, v) v), G (= -tau_g),                      eq. 2
    S_j (selection of the actuated velocities),            eq. 5
    Mbar = (S_j M^-1 S_j^T)^-1,  S_j^dagger = M^-1 S_j^T Mbar,   eq. 6
    Cbar = S_j^dagger^T C,  Gbar = S_j^dagger^T G,  Jbar = J S_j^dagger,   eq. 7
    Lambda = (Jbar Mbar^-1 Jbar^T)^-1,  J^dagger = Mbar^-1 Jbar^T Lambda,   eqs. 8, 10
    mu, p                                                  eq. 10
so that Lambda xdd + mu + p = F_e, F_e = J^dagger^T tau (eq. 9), with tau the actuated torques.

Floating base. Eq. 10 as printed (mu = J^dagger^T Cbar - Lambda Jbar_dot qbar_dot) is exact
for a fixed base. With the base free, xdd = J vdot + Jdot v also moves with the unactuated base,
which S_j^dagger does not see; we keep eq. 9 exact by carrying that drift in mu and p:
    xdd = Jbar qbar_dd + h_v + h_g,
    h_v = Jdot v - J (I - S_j^dagger S_j) M^-1 C,   h_g = -J (I - S_j^dagger S_j) M^-1 G,
    mu = J^dagger^T Cbar - Lambda h_v,   p = J^dagger^T Gbar - Lambda h_g,
which reduce to eq. 10 when S_j = I (then S_j^dagger S_j = I and h_v = Jdot v).

`selection` chooses the velocities that count as actuated (default: the 18 joints); `free`
restricts the model to a sub-chain with everything else held (the arm on a trunk that the legs
hold: free = selection = the arm's six joints, a fixed-base OSF).

A frame named in `spatial` is a 6-D task, the gripper's whole pose: x_dot = [v_WE; w_WE] (m/s,
rad/s, world; translational rows first, so that its first three rows are the position task),
J from Drake's spatial Jacobian with its rows swapped, and Lambda (6 x 6, kg and kg m^2), mu, p
(N and N m) by the same equations.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from locosoil.models.robots.robot import END_EFFECTOR, LEG_NAMES, actuated_joint_indices, foot_frame_name

TASK_FRAMES = tuple(foot_frame_name(leg) for leg in LEG_NAMES) + (END_EFFECTOR,)


_PLANT_CACHE = {}  # id(plant) -> (plant, the actuated velocity indices, frames by name): constants


def _Cached(plant):
    entry = _PLANT_CACHE.get(id(plant))
    if entry is None or entry[0] is not plant:
        entry = (plant, actuated_joint_indices(plant)[1], {})
        _PLANT_CACHE[id(plant)] = entry
    return entry


def _Frame(plant, name):
    frames = _Cached(plant)[2]
    if name not in frames:
        frames[name] = plant.GetFrameByName(name)
    return frames[name]


def actuated_velocity_indices(plant, joints=None) -> np.ndarray:
    """v indices of `joints` (names), or of the actuated joints in actuation order (None)."""
    if joints is None:
        return _Cached(plant)[1]
    return np.array([plant.GetJointByName(j).velocity_start() for j in joints])


@dataclasses.dataclass
class TaskSpace:
    """The OSF terms of one task point: a 3-D position task, or a spatial (6-D pose) task whose
    rows are [translational; rotational] (k = 3 or 6 below)."""

    frame: str
    p_W: np.ndarray  # m, position in world
    v_W: np.ndarray  # m/s
    J: np.ndarray  # k x n_free, d(x_dot)/d(v_free)
    Jdot_v: np.ndarray  # m/s^2 (and rad/s^2), bias acceleration
    Jbar: np.ndarray  # k x n_sel, eq. 7
    Lambda: np.ndarray  # kg (and kg m^2), k x k, eq. 10
    J_dagger: np.ndarray  # n_sel x k, dynamically consistent inverse
    mu: np.ndarray  # N, Coriolis and centrifugal, eq. 10 (floating-base exact, see module)
    p: np.ndarray  # N, gravity, eq. 10
    R_W: np.ndarray = None  # R_WE (3 x 3) of a spatial task (None: a position task)
    w_W: np.ndarray = None  # rad/s, w_WE of a spatial task (world)

    @property
    def spatial(self) -> bool:
        return self.R_W is not None


@dataclasses.dataclass
class OperationalSpaceModel:
    """The joint-space and actuated-space terms, plus one TaskSpace per task frame."""

    free: np.ndarray  # velocity indices in the model
    selection: np.ndarray  # indices (into free) of the actuated velocities
    M: np.ndarray
    Minv: np.ndarray  # M^-1 (symmetrized)
    C: np.ndarray  # C(q, v) v
    G: np.ndarray  # G(q) = -tau_g
    S: np.ndarray  # S_j, n_sel x n_free
    Mbar: np.ndarray
    S_dagger: np.ndarray  # n_free x n_sel
    Cbar: np.ndarray
    Gbar: np.ndarray
    tasks: dict  # frame name -> TaskSpace

    def task(self, frame: str) -> TaskSpace:
        return self.tasks[frame]


def _TaskKinematics(plant, context, frame, spatial: bool):
    """(J (3 or 6 x nv), Jdot v, p_W, R_W or None) of `frame`'s origin, world; a spatial task's
    rows [translational; rotational]."""
    world, kV = plant.world_frame(), JacobianWrtVariable.kV
    if not spatial:
        J = plant.CalcJacobianTranslationalVelocity(context, kV, frame, np.zeros(3), world, world)
        Jdot_v = plant.CalcBiasTranslationalAcceleration(context, kV, frame, np.zeros(3), world, world)[:, 0]
        return J, Jdot_v, plant.CalcPointsPositions(context, frame, np.zeros(3), world)[:, 0], None
    X_WE = frame.CalcPoseInWorld(context)
    J = plant.CalcJacobianSpatialVelocity(context, kV, frame, np.zeros(3), world, world)
    A = plant.CalcBiasSpatialAcceleration(context, kV, frame, np.zeros(3), world, world)
    return np.vstack([J[3:6], J[0:3]]), np.r_[A.translational(), A.rotational()], X_WE.translation(), \
        X_WE.rotation().matrix()


def CalcOperationalSpaceModel(plant, context, frames=TASK_FRAMES, selection=None, free=None,
                              task_inertias=True, spatial=(), tree=None):
    """Evaluates eqs. 5-10 at the context's state.

    Args:
        plant: a finalized MultibodyPlant.
        context: its context (positions and velocities are read).
        frames: names of the task frames.
        selection: velocity indices that are actuated (default: the 18 joints).
        free: velocity indices the model keeps (default: all 24); the others are held.
        task_inertias: False skips the actuated-space terms (Mbar, S_dagger, Cbar, Gbar) and each
            task's Jbar, Lambda, J_dagger, mu and p (left None): a controller that needs only
            M^-1, C, G and the tasks' kinematics saves their cost.
        spatial: names (among `frames`) of the 6-D pose tasks (see the module docstring).
        tree: a task_terms.TreeTaskTerms of this plant whose frames include `frames`: M, C, G and
            the tasks' kinematics from its one compiled call (Drake's to 1e-12), not from the plant;
            where its frames are `frames`, the whole model (task_terms.osf_arrays, compiled).
    """
    nv = plant.num_velocities()
    free = np.arange(nv) if free is None else np.asarray(free)
    selection = actuated_velocity_indices(plant) if selection is None else np.asarray(selection)
    sel = np.searchsorted(free, selection) if np.all(np.diff(free) > 0) else np.array(
        [int(np.nonzero(free == i)[0][0]) for i in selection])
    if tree is not None and tuple(frames) == tree.frames:  # the whole model in one compiled call
        return _CompiledModel(plant, context, tree, frames, free, sel, task_inertias, spatial)
    if tree is None:
        M_full = plant.CalcMassMatrix(context)
        C_full = plant.CalcBiasTerm(context)
        G_full = -plant.CalcGravityGeneralizedForces(context)
        v_full = plant.GetVelocities(context)

        def kinematics(name):
            return _TaskKinematics(plant, context, _Frame(plant, name), name in spatial)
    else:
        x_full = plant.GetPositionsAndVelocities(context)
        M_full, C_full, G_full, compiled = tree(x_full)
        v_full = x_full[plant.num_positions():]

        def kinematics(name):
            J, Jdot_v, p_W, R_W = compiled[name]
            return (J, Jdot_v, p_W, R_W) if name in spatial else (J[0:3], Jdot_v[0:3], p_W, None)
    M = M_full[np.ix_(free, free)]
    C, G = C_full[free], G_full[free]
    n = len(free)
    S = np.zeros((len(sel), n))
    S[np.arange(len(sel)), sel] = 1.0
    Minv = np.linalg.inv(M)
    Minv = 0.5 * (Minv + Minv.T)
    if not task_inertias:
        tasks = {}
        for name in frames:
            J_full, Jdot_v, p_W, R_W = kinematics(name)
            xd = J_full @ v_full
            tasks[name] = TaskSpace(name, p_W, xd[0:3], J_full[:, free], Jdot_v, None, None, None, None, None, R_W,
                                    None if R_W is None else xd[3:6])
        return OperationalSpaceModel(free, sel, M, Minv, C, G, S, None, None, None, None, tasks)
    Mbar = np.linalg.inv(S @ Minv @ S.T)  # eq. 6
    Mbar = 0.5 * (Mbar + Mbar.T)
    S_dagger = Minv @ S.T @ Mbar  # eq. 6
    Cbar, Gbar = S_dagger.T @ C, S_dagger.T @ G  # eq. 7
    P_base = np.eye(n) - S_dagger @ S  # the unactuated drift
    Mbar_inv = S @ Minv @ S.T  # = Mbar^-1 by eq. 6, no second inverse
    tasks = {}
    for name in frames:
        J_full, Jdot_v, p_W, R_W = kinematics(name)
        J = J_full[:, free]
        Jbar = J @ S_dagger  # eq. 7
        Lambda = np.linalg.inv(Jbar @ Mbar_inv @ Jbar.T)  # eq. 10
        Lambda = 0.5 * (Lambda + Lambda.T)
        J_dagger = Mbar_inv @ Jbar.T @ Lambda
        h_v = Jdot_v - J @ P_base @ Minv @ C
        h_g = -J @ P_base @ Minv @ G
        mu = J_dagger.T @ Cbar - Lambda @ h_v
        p = J_dagger.T @ Gbar - Lambda @ h_g
        xd = J_full @ v_full
        tasks[name] = TaskSpace(name, p_W, xd[0:3], J, Jdot_v, Jbar, Lambda, J_dagger, mu, p, R_W,
                                None if R_W is None else xd[3:6])
    return OperationalSpaceModel(free, sel, M, Minv, C, G, S, Mbar, S_dagger, Cbar, Gbar, tasks)


def _CompiledModel(plant, context, tree, frames, free, sel, task_inertias, spatial):
    """CalcOperationalSpaceModel from `tree`'s two compiled calls (task_terms: the tree's terms, then
    task_terms.osf_arrays, the same equations)."""
    x = plant.GetPositionsAndVelocities(context)
    arrays, p_W, R_W, Jdot_v = tree.Model(x, frames, free, sel, task_inertias, spatial)
    M, Minv, C, G, S, xd, J, Mbar, S_dagger, Cbar, Gbar, Jbar, Lam, Jdag, mu, p = arrays
    ti = bool(task_inertias)
    tasks = {}
    for k, name in enumerate(frames):
        r = 6 if name in spatial else 3
        tasks[name] = TaskSpace(name, p_W[k], xd[k, 0:3], J[k, :r], Jdot_v[k, :r], Jbar[k, :r] if ti else None,
                                Lam[k, :r, :r] if ti else None, Jdag[k, :, :r] if ti else None, mu[k, :r] if ti else None,
                                p[k, :r] if ti else None, R_W[k] if r == 6 else None, xd[k, 3:6] if r == 6 else None)
    if not ti:
        Mbar = S_dagger = Cbar = Gbar = None
    return OperationalSpaceModel(free, sel, M, Minv, C, G, S, Mbar, S_dagger, Cbar, Gbar, tasks)
