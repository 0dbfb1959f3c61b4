"""A floating-base robot's rigid-body tree, read from a MultibodyPlant, with its mass matrix, its
bias term and the feet's mobility compiled (numba, the `fast` extra; plain Python without it, the
same results): what the soil's implicit step refreshes (systems/soil/soil_contact_force.py), at
about a tenth of the cost of the same terms from Drake through Python.

The tree: one quaternion floating joint from the world to the base body B (both of its frames the
bodies' own), and below it revolute joints and welds (the three robots' joints; any other type is
refused in one line). Each body C hangs from its parent P by its inboard joint, whose frame F is
fixed in P (X_PF) and frame M in C (X_CM): X_PC = X_PF X_FM(q) X_CM^-1, with X_FM a rotation by q
about the joint's unit axis (in F) or a weld's fixed X_FM.

Everything is computed in the world frame about the world origin O (Featherstone's spatial
algebra): a body's spatial velocity V = [w; v_O] (v_O the velocity of the body-fixed point at O),
a revolute joint's motion subspace s = [a; o x a] (a its world axis, o its origin), the floating
joint's six S_b = [[I, 0], [[p_WB]x, I]] for v = [w_WB; v_WBo] (Drake's order, world frame), and a
body's spatial inertia about O
    I_O = [[I_cm + m ([c]x [c]x^T), m [c]x], [m [c]x^T, m I]]   (c its centre of mass in world).
- Mass matrix (composite-rigid-body algorithm): M_ij = s_i^T Ic_k s_j for dof j on the path from
  the base to dof i's body k (Ic_k the composite inertia of k's subtree), 0 across branches.
- Bias, C(q, v) v - tau_g (recursive Newton-Euler with q_ddot = 0 and the base accelerated by -g):
  A_C = A_P + (V_P x s) q_dot, f_k = I_k A_k + V_k x* (I_k V_k), tau_i = s_i^T (sum of f over
  the subtree of dof i's body); the base's A_B = [0; v_WBo x w_WB - g].
- A point P's translational Jacobian: the column of dof i is v_O + w x p_WP of its s = [w; v_O].
- The feet's mobility terms (soil_reference.feet_mobility's layout): W = J M^-1 J^T,
  J M^-1 B and J M^-1 (tau_g - C v), as (L^-1 J^T)^T (L^-1 [J^T B tau_g - C v]) with M = L L^T.
The arrays come from the plant by `tree_model.TreeArrays` (the bodies' default parameters).
tests/test_floating_tree.py checks M, the bias
and the mobility against Drake's on the paper's robot, the B1 + Z1 and the Go2 + Z1 to 1e-12.
"""

import math

import numpy as np

# Called by its own name (see systems/soil/soil_kernel.py: a dispatcher bound to another name is slower).
from locosoil.systems.multibody import leg_dynamics
from locosoil.systems.multibody.leg_dynamics import _axis_rotation, _matmul
from locosoil.systems.multibody.serial_leg import FlushStaleCallers, trunk_rotation

try:  # numba is the `fast` extra; without it the kernels are plain Python (slow, same results)
    from numba import njit
except ImportError:  # pragma: no cover - exercised where numba is absent
    def njit(*args, **kwargs):
        return (lambda f: f) if not args or not callable(args[0]) else args[0]

# A body's row (tree_model.TreeArrays): R_PF (9, row-major), p_PF (3), R_MC (9) and p_MC (3) (X_CM's inverse), the joint's
# axis in F (3), mass (kg), the centre of mass in C (3, m), the rotational inertia about it in C
# (9, kg m^2).
TREE_WIDTH = 40
BASE, REVOLUTE, WELD = 0, 1, 2


@njit(cache=True)
def _cross(a, b, out):
    out[0], out[1], out[2] = a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]


@njit(cache=True)
def _matvec(A, v, out):
    """out = A v (small, dense; no BLAS call)."""
    for r in range(A.shape[0]):
        acc = 0.0
        for c in range(A.shape[1]):
            acc += A[r, c] * v[c]
        out[r] = acc


@njit(cache=True)
def _motion_cross(V, s, out):
    """[w; v] x [a; b] = [w x a; w x b + v x a] (6 each)."""
    w0, w1, w2, v0, v1, v2 = V[0], V[1], V[2], V[3], V[4], V[5]
    a0, a1, a2, b0, b1, b2 = s[0], s[1], s[2], s[3], s[4], s[5]
    out[0], out[1], out[2] = w1 * a2 - w2 * a1, w2 * a0 - w0 * a2, w0 * a1 - w1 * a0
    out[3] = w1 * b2 - w2 * b1 + v1 * a2 - v2 * a1
    out[4] = w2 * b0 - w0 * b2 + v2 * a0 - v0 * a2
    out[5] = w0 * b1 - w1 * b0 + v0 * a1 - v1 * a0


@njit(cache=True)
def _force_cross(V, f, out):
    """[w; v] x* [n; f] = [w x n + v x f; w x f] (6 each)."""
    w0, w1, w2, v0, v1, v2 = V[0], V[1], V[2], V[3], V[4], V[5]
    n0, n1, n2, f0, f1, f2 = f[0], f[1], f[2], f[3], f[4], f[5]
    out[0] = w1 * n2 - w2 * n1 + v1 * f2 - v2 * f1
    out[1] = w2 * n0 - w0 * n2 + v2 * f0 - v0 * f2
    out[2] = w0 * n1 - w1 * n0 + v0 * f1 - v1 * f0
    out[3], out[4], out[5] = w1 * f2 - w2 * f1, w2 * f0 - w0 * f2, w0 * f1 - w1 * f0


@njit(cache=True)
def tree_state(x, nq, tree, parent, kind, qi, vi, R, p, V, S, inertia):
    """The tree at state x: per body R_WC (nb x 3 x 3), p_WC (nb x 3), V (nb x 6, about O), the
    inboard dof's s (nb x 6, 0 for a weld and the base) and I_O (nb x 6 x 6)."""
    R[0] = trunk_rotation(x)
    for k in range(3):
        p[0, k] = x[4 + k]
        V[0, k] = x[nq + k]
    _cross(p[0], x[nq:nq + 3], V[0, 3:6])
    for k in range(3):
        V[0, 3 + k] += x[nq + 3 + k]
    S[0, :] = 0.0
    R_WF, R_WM, Rot, t3 = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)), np.empty(3)
    p_WF, a_W = np.empty(3), np.empty(3)
    for c in range(1, tree.shape[0]):
        P = parent[c]
        _matmul(R[P], tree[c, 0:9].reshape(3, 3), R_WF)
        _matvec(R[P], tree[c, 9:12], t3)
        for k in range(3):
            p_WF[k] = p[P, k] + t3[k]
        for k in range(6):
            V[c, k] = V[P, k]
            S[c, k] = 0.0
        if kind[c] == REVOLUTE:
            _axis_rotation(tree[c, 24:27], x[qi[c]], Rot)
            _matmul(R_WF, Rot, R_WM)
            _matvec(R_WF, tree[c, 24:27], a_W)
            for k in range(3):
                S[c, k] = a_W[k]
            _cross(p_WF, a_W, t3)
            qd = x[nq + vi[c]]
            for k in range(3):
                S[c, 3 + k] = t3[k]
            for k in range(6):
                V[c, k] += S[c, k] * qd
        else:
            R_WM[:, :] = R_WF
        _matmul(R_WM, tree[c, 12:21].reshape(3, 3), R[c])
        _matvec(R_WM, tree[c, 21:24], t3)
        for k in range(3):
            p[c, k] = p_WF[k] + t3[k]
    Icm, tmp = np.empty((3, 3)), np.empty((3, 3))
    cW = np.empty(3)
    for b in range(tree.shape[0]):
        m = tree[b, 27]
        _matvec(R[b], tree[b, 28:31], cW)
        for k in range(3):
            cW[k] += p[b, k]
        _matmul(R[b], tree[b, 31:40].reshape(3, 3), tmp)
        for r in range(3):
            for c in range(3):
                Icm[r, c] = tmp[r, 0] * R[b, c, 0] + tmp[r, 1] * R[b, c, 1] + tmp[r, 2] * R[b, c, 2]
        c0, c1, c2 = cW[0], cW[1], cW[2]
        cc = c0 * c0 + c1 * c1 + c2 * c2
        I = inertia[b]
        for r in range(3):
            for c in range(3):
                I[r, c] = Icm[r, c] + m * ((cc if r == c else 0.0) - cW[r] * cW[c])
                I[3 + r, 3 + c] = m if r == c else 0.0
        # m [c]x (top right) and its transpose (bottom left)
        I[0, 3], I[0, 4], I[0, 5] = 0.0, -m * c2, m * c1
        I[1, 3], I[1, 4], I[1, 5] = m * c2, 0.0, -m * c0
        I[2, 3], I[2, 4], I[2, 5] = -m * c1, m * c0, 0.0
        for r in range(3):
            for c in range(3):
                I[3 + r, c] = I[c, 3 + r]


@njit(cache=True)
def _base_subspace(p_B, Sb):
    """S_b (6 x 6) into Sb: the floating joint's motion subspace about O, for v = [w_WB; v_WBo]."""
    Sb[:, :] = 0.0
    e = np.zeros(3)
    t = np.empty(3)
    for k in range(3):
        e[:] = 0.0
        e[k] = 1.0
        Sb[k, k] = 1.0
        _cross(p_B, e, t)
        Sb[3, k], Sb[4, k], Sb[5, k] = t[0], t[1], t[2]
        Sb[3 + k, 3 + k] = 1.0


@njit(cache=True)
def _subspace_t(Sb, F, out):
    """out = S_b^T F (6)."""
    for c in range(6):
        acc = 0.0
        for r in range(6):
            acc += Sb[r, c] * F[r]
        out[c] = acc


@njit(cache=True)
def bias_accelerations(x, nq, parent, kind, vi, V, S, gravity, A):
    """A (nb x 6): the bodies' spatial accelerations about O with q_ddot = 0 and the base accelerated
    by -g (gravity; zeros: none), from tree_state's V and S: A_B = [0; v_WBo x w_WB - g],
    A_C = A_P + (V_P x s) q_dot."""
    t3, t6 = np.empty(3), np.empty(6)
    _cross(x[nq + 3:nq + 6], x[nq:nq + 3], t3)
    A[0, 0:3] = 0.0
    for k in range(3):
        A[0, 3 + k] = t3[k] - gravity[k]
    for b in range(1, A.shape[0]):
        for k in range(6):
            A[b, k] = A[parent[b], k]
        if kind[b] == REVOLUTE:
            _motion_cross(V[parent[b]], S[b], t6)
            qd = x[nq + vi[b]]
            for k in range(6):
                A[b, k] += t6[k] * qd


@njit(cache=True)
def subtree_torques(f, parent, kind, vi, S, Sb, tau):
    """tau (nv) = each dof's subspace against the sum of the bodies' spatial forces f (nb x 6,
    summed in place) over its subtree: the base's S_b^T f_0, a revolute's s_i^T f_i."""
    for b in range(f.shape[0] - 1, 0, -1):
        for k in range(6):
            f[parent[b], k] += f[b, k]
    t6 = np.empty(6)
    _subspace_t(Sb, f[0], t6)
    for k in range(6):
        tau[k] = t6[k]
    for b in range(1, f.shape[0]):
        if kind[b] == REVOLUTE:
            acc = 0.0
            for k in range(6):
                acc += S[b, k] * f[b, k]
            tau[vi[b]] = acc


@njit(cache=True)
def mass_matrix_and_bias(x, nq, nv, tree, parent, kind, qi, vi, gravity, M, bias, R, p, V, S, inertia):
    """M (nv x nv) and the bias C(q, v) v - tau_g (nv) at state x into M and bias (see the module
    docstring); the tree's state into R, p, V, S, inertia (tree_state's)."""
    tree_state(x, nq, tree, parent, kind, qi, vi, R, p, V, S, inertia)
    nb = tree.shape[0]
    Ic = inertia.copy()
    for b in range(nb - 1, 0, -1):
        Ic[parent[b]] += Ic[b]
    Sb = np.empty((6, 6))
    _base_subspace(p[0], Sb)
    F, t6 = np.empty(6), np.empty(6)
    M[:, :] = 0.0
    for c in range(6):
        _matvec(Ic[0], Sb[:, c], F)
        _subspace_t(Sb, F, t6)
        for r in range(6):
            M[r, c] = t6[r]
    for b in range(1, nb):
        if kind[b] != REVOLUTE:
            continue
        i = vi[b]
        _matvec(Ic[b], S[b], F)
        acc = 0.0
        for k in range(6):
            acc += S[b, k] * F[k]
        M[i, i] = acc
        a = parent[b]
        while a > 0:
            if kind[a] == REVOLUTE:
                acc = 0.0
                for k in range(6):
                    acc += S[a, k] * F[k]
                M[i, vi[a]] = acc
                M[vi[a], i] = acc
            a = parent[a]
        _subspace_t(Sb, F, t6)
        for k in range(6):
            M[k, i] = t6[k]
            M[i, k] = t6[k]
    # Recursive Newton-Euler, q_ddot = 0, gravity as the base's acceleration -g.
    A = np.zeros((nb, 6))
    f = np.empty((nb, 6))
    IV = np.empty(6)
    bias_accelerations(x, nq, parent, kind, vi, V, S, gravity, A)
    for b in range(nb):
        _matvec(inertia[b], V[b], IV)
        _force_cross(V[b], IV, t6)
        _matvec(inertia[b], A[b], F)
        for k in range(6):
            f[b, k] = F[k] + t6[k]
    subtree_torques(f, parent, kind, vi, S, Sb, bias)


@njit(cache=True)
def points_jacobian(parent, kind, vi, p, S, rows, points, R, J):
    """J (3 n x nv, its shape given): the translational Jacobians w.r.t. v (world) of points (n x 3, in their bodies'
    frames) on bodies `rows`, from tree_state's R, p, S."""
    J[:, :] = 0.0
    t, P = np.empty(3), np.empty(3)
    for k in range(rows.shape[0]):
        b = rows[k]
        _matvec(R[b], points[k], P)
        for c in range(3):
            P[c] += p[b, c]
        d0, d1, d2 = P[0] - p[0, 0], P[1] - p[0, 1], P[2] - p[0, 2]
        # the base: e_c x (P - p_B) for w_c, e_c for v_c
        J[3 * k + 1, 0], J[3 * k + 2, 0] = -d2, d1
        J[3 * k, 1], J[3 * k + 2, 1] = d2, -d0
        J[3 * k, 2], J[3 * k + 1, 2] = -d1, d0
        for c in range(3):
            J[3 * k + c, 3 + c] = 1.0
        a = b
        while a > 0:
            if kind[a] == REVOLUTE:
                _cross(S[a, 0:3], P, t)
                for c in range(3):
                    J[3 * k + c, vi[a]] = S[a, 3 + c] + t[c]
            a = parent[a]


@njit(cache=True)
def _cholesky_forward(M, B):
    """L^-1 B with M = L L^T (M SPD; M and B copied)."""
    n = M.shape[0]
    L = np.zeros((n, n))
    for j in range(n):
        acc = M[j, j]
        for k in range(j):
            acc -= L[j, k] * L[j, k]
        L[j, j] = math.sqrt(acc)
        for i in range(j + 1, n):
            acc = M[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            L[i, j] = acc / L[j, j]
    Y = B.copy()
    for i in range(n):
        for k in range(i):
            f = L[i, k]
            if f != 0.0:
                for c in range(Y.shape[1]):
                    Y[i, c] -= f * Y[k, c]
        inv = 1.0 / L[i, i]
        for c in range(Y.shape[1]):
            Y[i, c] *= inv
    return Y


@njit(cache=True)
def feet_mobility_terms(x, nq, nv, tree, parent, kind, qi, vi, gravity, rows, points, B, out):
    """[1, W, J M^-1 B, J M^-1 (tau_g - C v)] (soil_reference.feet_mobility's layout, flat) into
    out, for the feet at `rows`, `points` (FootPoints') and the actuation matrix B (nv x na)."""
    nb = tree.shape[0]
    R, p = np.empty((nb, 3, 3)), np.empty((nb, 3))
    V, S, inertia = np.empty((nb, 6)), np.empty((nb, 6)), np.empty((nb, 6, 6))
    M, bias = np.empty((nv, nv)), np.empty(nv)
    mass_matrix_and_bias(x, nq, nv, tree, parent, kind, qi, vi, gravity, M, bias, R, p, V, S, inertia)
    m, na = 3 * rows.shape[0], B.shape[1]
    J = np.empty((m, nv))
    points_jacobian(parent, kind, vi, p, S, rows, points, R, J)
    rhs = np.empty((nv, m + na + 1))
    rhs[:, 0:m] = J.T
    rhs[:, m:m + na] = B
    rhs[:, m + na] = -bias
    Y = _cholesky_forward(M, rhs)  # J M^-1 X = (L^-1 J^T)^T (L^-1 X)
    JX = Y[:, 0:m].T.copy() @ Y
    out[0] = 1.0
    for r in range(m):
        for c in range(m):
            out[1 + m * r + c] = JX[r, c]
        for c in range(na):
            out[1 + m * m + na * r + c] = JX[r, m + c]
        out[1 + m * m + m * na + r] = JX[r, m + na]


FlushStaleCallers(tree_state, mass_matrix_and_bias, feet_mobility_terms, sources=[leg_dynamics.__file__])  # their
# cache holds leg_dynamics' _matmul and _axis_rotation (and serial_leg's trunk_rotation)
