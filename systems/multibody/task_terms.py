"""The Operational Space Formulation's joint-space and task terms from the compiled floating tree
(systems/multibody/floating_tree.py): M, C (= C(q, v) v), G (= -tau_g) and, per task frame, its
origin's position, Jacobian and bias acceleration, in one compiled call. What
`operational_space.CalcOperationalSpaceModel` otherwise asks of the plant through Python (three
joint-space terms and three calls a task frame, ~15 calls a leg-MPC tick: measured 150 us at a
settled trot's state, 300 in the loop); tests/test_task_terms.py holds it to Drake's to 1e-12.

Per task frame E on body b (X_bE fixed in b; its origin P_W = R_Wb p_bE + p_Wb):
- J (6 x nv, world): rows [translational; rotational], the translational row of dof i that of
  the point (floating_tree.points_jacobian), the rotational row the dof's axis (w_c for the base's
  rotation, 0 for its translation, a revolute's world axis a for each ancestor joint);
- the bias acceleration Jdot v (6): from the spatial accelerations with q_ddot = 0 and no gravity
  (Featherstone's, about the world origin O: the base's A_B = [0; v_WBo x w_WB], a child's
  A_C = A_P + (V_P x s) q_dot), the point's a_P = a_O + alpha x P_W + w x v_P (v_P = v_O + w x P_W)
  and the rotational alpha;
- R_WE (3 x 3).
G is the recursive Newton-Euler with v = 0 (every body accelerated by -g): f_b = I_b [0; -g],
tau_i = s_i^T (the subtree's f); C is the tree's bias less G.
"""

import numpy as np

from locosoil.systems.multibody import floating_tree, leg_dynamics
from locosoil.systems.multibody.floating_tree import (REVOLUTE, _base_subspace, _cross, _matvec, bias_accelerations,
                                                     mass_matrix_and_bias, points_jacobian, subtree_torques)
from locosoil.systems.multibody.leg_dynamics import _matmul
from locosoil.systems.multibody.serial_leg import FlushStaleCallers
from locosoil.models.errors import ParameterError
from locosoil.systems.multibody.tree_model import FootPoints, TreeArrays

try:  # numba is the `fast` extra; without it the kernel is plain Python (slow, same results)
    from numba import njit
except ImportError:  # pragma: no cover - exercised where numba is absent
    def njit(*args, **kwargs):
        return (lambda f: f) if not args or not callable(args[0]) else args[0]


@njit(cache=True)
def task_terms(x, nq, nv, tree, parent, kind, qi, vi, gravity, rows, points, R_bE, M, C, G, J, Jdot_v, p_W, R_W):
    """M (nv x nv), C, G (nv) and per task k (rows[k]: its body's row, points[k], R_bE[k]: its
    frame in the body) J[k] (6 x nv), Jdot_v[k] (6), p_W[k] (3), R_W[k] (3 x 3) at plant state x
    (see the module docstring), into the arrays given."""
    nb = tree.shape[0]
    R, p = np.empty((nb, 3, 3)), np.empty((nb, 3))
    V, S, inertia = np.empty((nb, 6)), np.empty((nb, 6)), np.empty((nb, 6, 6))
    mass_matrix_and_bias(x, nq, nv, tree, parent, kind, qi, vi, gravity, M, C, R, p, V, S, inertia)
    # G: v = 0, every body accelerated by -g.
    f = np.zeros((nb, 6))
    Ag = np.zeros(6)
    for k in range(3):
        Ag[3 + k] = -gravity[k]
    t6 = np.empty(6)
    for b in range(nb):
        _matvec(inertia[b], Ag, t6)
        for k in range(6):
            f[b, k] = t6[k]
    Sb = np.empty((6, 6))
    _base_subspace(p[0], Sb)
    subtree_torques(f, parent, kind, vi, S, Sb, G)
    for i in range(nv):
        C[i] -= G[i]
    # The spatial accelerations with q_ddot = 0, no gravity.
    A = np.empty((nb, 6))
    bias_accelerations(x, nq, parent, kind, vi, V, S, np.zeros(3), A)
    Jt = np.empty((3 * rows.shape[0], nv))  # the points' translational Jacobians
    points_jacobian(parent, kind, vi, p, S, rows, points, R, Jt)
    t3 = np.empty(3)
    P, vP, u = np.empty(3), np.empty(3), np.empty(3)
    for k in range(rows.shape[0]):
        b = rows[k]
        _matvec(R[b], points[k], P)
        for c in range(3):
            P[c] += p[b, c]
            p_W[k, c] = P[c]
        _matmul(R[b], R_bE[k], R_W[k])
        Jk = J[k]  # [translational; rotational]: e_c for the base's w_c, each ancestor revolute's axis
        Jk[0:3] = Jt[3 * k:3 * k + 3]
        Jk[3:6] = 0.0
        for c in range(3):
            Jk[3 + c, c] = 1.0
        a = b
        while a > 0:
            if kind[a] == REVOLUTE:
                for c in range(3):
                    Jk[3 + c, vi[a]] = S[a, c]
            a = parent[a]
        # a_P = a_O + alpha x P + w x v_P, v_P = v_O + w x P
        _cross(V[b, 0:3], P, t3)
        for c in range(3):
            vP[c] = V[b, 3 + c] + t3[c]
        _cross(A[b, 0:3], P, t3)
        _cross(V[b, 0:3], vP, u)
        for c in range(3):
            Jdot_v[k, c] = A[b, 3 + c] + t3[c] + u[c]
            Jdot_v[k, 3 + c] = A[b, c]


@njit(cache=True)
def osf_arrays(M_full, C_full, G_full, J_full, Jdot_v, rows, free, sel, v_full, task_inertias):
    """CalcOperationalSpaceModel's arrays (operational_space's module docstring, eqs. 5-10) from the
    joint-space terms and the tasks' J (n x 6 x nv) and Jdot v (n x 6), task k's first rows[k] rows
    (3: a position task, 6: a pose), restricted to the velocities `free`, `sel` (indices into free)
    actuated: (M, Minv, C, G, S, xd (n x 6: J v), J (n x 6 x n_free)) and, with task_inertias,
    (Mbar, S_dagger, Cbar, Gbar, Jbar (n x 6 x n_sel), Lambda (n x 6 x 6), J_dagger (n x n_sel x
    6), mu, p (n x 6)); without, those are empty."""
    nf, ns, nt = free.size, sel.size, rows.size
    M, C, G = np.empty((nf, nf)), np.empty(nf), np.empty(nf)
    for a in range(nf):
        C[a], G[a] = C_full[free[a]], G_full[free[a]]
        for b in range(nf):
            M[a, b] = M_full[free[a], free[b]]
    Mi = np.linalg.inv(M)
    Minv = 0.5 * (Mi + Mi.T)
    S = np.zeros((ns, nf))
    for a in range(ns):
        S[a, sel[a]] = 1.0
    J, xd = np.zeros((nt, 6, nf)), np.zeros((nt, 6))
    for k in range(nt):
        for r in range(rows[k]):
            acc = 0.0
            for c in range(v_full.size):
                acc += J_full[k, r, c] * v_full[c]
            xd[k, r] = acc
            for a in range(nf):
                J[k, r, a] = J_full[k, r, free[a]]
    Jbar, Lam, Jdag, mu, p = np.zeros((nt, 6, ns)), np.zeros((nt, 6, 6)), np.zeros((nt, ns, 6)), np.zeros((nt, 6)), \
        np.zeros((nt, 6))
    if not task_inertias:
        e = np.empty((0, 0))
        return M, Minv, C, G, S, xd, J, e, e, np.empty(0), np.empty(0), Jbar, Lam, Jdag, mu, p
    Mbar_inv = np.empty((ns, ns))  # S M^-1 S^T: M^-1's actuated block
    for a in range(ns):
        for b in range(ns):
            Mbar_inv[a, b] = Minv[sel[a], sel[b]]
    Mb = np.linalg.inv(Mbar_inv)  # eq. 6
    Mbar = 0.5 * (Mb + Mb.T)
    S_dagger = Minv @ np.ascontiguousarray(S.T) @ Mbar  # eq. 6
    Cbar, Gbar = S_dagger.T @ C, S_dagger.T @ G  # eq. 7
    P_base = np.eye(nf) - S_dagger @ S  # the unactuated drift
    PMC, PMG = P_base @ (Minv @ C), P_base @ (Minv @ G)
    for k in range(nt):
        r = rows[k]
        Jk = np.ascontiguousarray(J[k, :r])
        Jb = Jk @ S_dagger  # eq. 7
        L = np.linalg.inv(Jb @ Mbar_inv @ np.ascontiguousarray(Jb.T))  # eq. 10
        L = 0.5 * (L + L.T)
        Jd = Mbar_inv @ np.ascontiguousarray(Jb.T) @ L
        h_v = Jdot_v[k, :r] - Jk @ PMC
        h_g = -(Jk @ PMG)
        Jbar[k, :r], Lam[k, :r, :r], Jdag[k, :, :r] = Jb, L, Jd
        mu[k, :r] = Jd.T @ Cbar - L @ h_v
        p[k, :r] = Jd.T @ Gbar - L @ h_g
    return M, Minv, C, G, S, xd, J, Mbar, S_dagger, Cbar, Gbar, Jbar, Lam, Jdag, mu, p


FlushStaleCallers(task_terms, osf_arrays, sources=[floating_tree.__file__, leg_dynamics.__file__])  # their cache holds
# the tree's kernels


class TreeTaskTerms:
    """`task_terms` of `plant` for the frames named in `frames`: `(M, C, G, tasks)` of plant state x,
    tasks by name as (J (6 x nv), Jdot_v (6), p_W (3), R_W (3 x 3)). Raises ParameterError for a
    plant that is not a floating tree of revolute joints and welds (tree_model.TreeArrays)."""

    def __init__(self, plant, frames):
        tree, parent, kind, qi, vi, bodies = TreeArrays(plant)
        self.frames = tuple(frames)
        objs = [plant.GetFrameByName(name) for name in self.frames]
        rows, points = FootPoints(plant, objs, bodies)
        R_bE = np.array([f.GetFixedPoseInBodyFrame().rotation().matrix() for f in objs]).reshape(len(objs), 3, 3)
        gravity = np.array(plant.gravity_field().gravity_vector(), float)
        self._nq, self._nv, n = plant.num_positions(), plant.num_velocities(), len(objs)
        self._arrays = (tree, parent, kind, qi, vi, gravity, rows, points, np.ascontiguousarray(R_bE))
        self._n = n
        x0 = plant.GetPositionsAndVelocities(plant.CreateDefaultContext())  # the kernels loaded now, not at a first tick
        self.Model(x0, self.frames, np.arange(self._nv), np.arange(6, self._nv), True, ())

    def __call__(self, x):
        M, C, G, J, Jdot_v, p_W, R_W = self._Terms(x)
        return M, C, G, {name: (J[k], Jdot_v[k], p_W[k], R_W[k]) for k, name in enumerate(self.frames)}

    def _Terms(self, x):
        nv, n = self._nv, self._n
        M, C, G = np.empty((nv, nv)), np.empty(nv), np.empty(nv)
        J, Jdot_v, p_W, R_W = np.empty((n, 6, nv)), np.empty((n, 6)), np.empty((n, 3)), np.empty((n, 3, 3))
        task_terms(np.asarray(x, float), self._nq, nv, *self._arrays, M, C, G, J, Jdot_v, p_W, R_W)
        return M, C, G, J, Jdot_v, p_W, R_W

    def Model(self, x, frames, free, sel, task_inertias: bool, spatial):
        """(osf_arrays' sixteen, p_W (n x 3), R_W (n x 3 x 3), Jdot_v (n x 6)) at plant state x for
        `frames` (all of this object's, in its order; `spatial` the pose tasks among them)."""
        if tuple(frames) != self.frames:
            raise ValueError(f"frames {tuple(frames)}: this TreeTaskTerms holds {self.frames}")
        M, C, G, J, Jdot_v, p_W, R_W = self._Terms(x)
        rows = np.array([6 if f in spatial else 3 for f in self.frames], np.int64)
        out = osf_arrays(M, C, G, J, Jdot_v, rows, np.asarray(free, np.int64), np.asarray(sel, np.int64),
                         np.ascontiguousarray(x[self._nq:], float), bool(task_inertias))
        return out, p_W, R_W, Jdot_v


def CompiledTaskTerms(plant, frames):
    """A TreeTaskTerms of `plant` for `frames`, or None where the plant is no floating tree of
    revolute joints and welds (CalcOperationalSpaceModel then asks the plant)."""
    try:
        return TreeTaskTerms(plant, frames)
    except ParameterError:
        return None
