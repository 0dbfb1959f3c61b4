"""The leg MPC's model (LegForceMpc's module docstring): the trunk's dynamics under the foot forces
with each foot's soil as a first-order lag, held at zero order over the controller period, and
each foot's friction pyramid on the ground under it. Pure functions of numpy arrays.

State x (NX = 16): trunk position error (m), orientation error (rad), angular and linear velocity
(world), each foot's sinkage (m); input u (12): the foot forces (N, world).
"""

import math

import numpy as np

from locosoil.models.robots.robot import LEG_NAMES

try:  # numba is the `fast` extra; without it the kernel is plain Python (slow, same results)
    from numba import njit
except ImportError:  # pragma: no cover - exercised where numba is absent
    def njit(*args, **kwargs):
        return (lambda f: f) if not args or not callable(args[0]) else args[0]

N_FEET = len(LEG_NAMES)
NX = 12 + N_FEET


def soil_time_constant(K: float, B: float) -> float:
    """tau = B / K (s) of a foot's soil lag, at least 10 us (below it the soil is quasi-static)."""
    return max(B / K, 1e-5)


def LegModel(Psi, K, Bs, T: float):
    """(A, B, B_w) of the leg MPC's model, ZOH at period T (s): the trunk driven by the foot
    forces through Psi (6 x 12), the feet's sinkage through the soil B_i d_dot + K_i d = f_z,i;
    B_w takes the base's drift and disturbance accelerations (6).

    In closed form (the exact zero-order hold; `LegModelContinuous` gives the continuous model
    whose matrix exponential it equals, tests/test_linear_mpc.py): the trunk is a double
    integrator, p += T v + T^2/2 a, v += T a (and theta, w alike); each foot's sinkage a first-order
    lag, d += (1 - e^(-T/tau)) (f_z / K - d) with tau = B / K. The exponential of the 34 x 34 block
    cost 65-300 us a linearization (its squarings grow with the soil's stiffness), this ~10."""
    Psi = np.asarray(Psi, float)
    h2 = 0.5 * T * T
    A = np.eye(NX)
    A[0:3, 9:12] = T * np.eye(3)  # p += T v
    A[3:6, 6:9] = T * np.eye(3)  # theta += T w
    B = np.zeros((NX, 3 * N_FEET))
    B[0:3], B[3:6] = h2 * Psi[3:6], h2 * Psi[0:3]
    B[6:12] = T * Psi
    Bw = np.zeros((NX, 6))
    Bw[0:3, 3:6] = h2 * np.eye(3)
    Bw[3:6, 0:3] = h2 * np.eye(3)
    Bw[6:12] = T * np.eye(6)
    for i in range(N_FEET):
        decay = math.exp(-T / soil_time_constant(K[i], Bs[i]))
        A[12 + i, 12 + i] = decay
        B[12 + i, 3 * i + 2] = (1.0 - decay) / K[i]
    return A, B, Bw


def LegModelContinuous(Psi, K, Bs):
    """(A_c, B_c, Bw_c): the continuous model LegModel holds at zero order (its reference: the
    matrix exponential of these, condensed_model.zoh_discretize, equals LegModel)."""
    nu = 3 * N_FEET
    A_c = np.zeros((NX, NX))
    A_c[0:3, 9:12] = np.eye(3)  # p_dot = v
    A_c[3:6, 6:9] = np.eye(3)  # theta_dot = w
    B_c = np.zeros((NX, nu))
    B_c[6:12] = Psi
    Bw_c = np.zeros((NX, 6))
    Bw_c[6:12] = np.eye(6)
    for i in range(N_FEET):  # soil: B_i d_dot = f_z - K_i d
        tau_soil = soil_time_constant(K[i], Bs[i])
        A_c[12 + i, 12 + i] = -1.0 / tau_soil
        B_c[12 + i, 3 * i + 2] = 1.0 / (K[i] * tau_soil)
    return A_c, B_c, Bw_c


def friction_pyramid(mu: float, grad=(0.0, 0.0)) -> np.ndarray:
    """The pyramid's rows (4 x 3) on a foot's world force f, rows @ f <= 0: |t_1 . f| + |t_2 . f|
    <= mu n . f in the frame of the ground under it (normal n, tangents t_1 in the x-z plane and
    t_2 = n x t_1) from the ground's gradient (dz/dx, dz/dy); on flat ground [+-1, +-1, -mu].

    The pyramid is inscribed in Coulomb's cone |f_t| <= mu f_n, its edges on the cone along the
    tangents (where a trot pushes and a pace holds its roll) and 0.71 of it on the diagonals. The
    square |t_a . f| <= mu n . f circumscribes the cone: along a diagonal it asks sqrt(2) mu, and a
    foot that the soil holds to mu slides. On dry sand (usable traction measured 0.57, the pyramid
    0.85 of it, 0.48) the trot at 0.3-0.5 m/s fell at 2.5-6.25 s with the square; a rear foot pushing
    0.44 and 0.33 of its load along x and y (0.55 in all) slid 0.3 m in one stance.
    """
    gx, gy = float(grad[0]), float(grad[1])
    n = np.array([-gx, -gy, 1.0]) / math.sqrt(gx * gx + gy * gy + 1.0)
    t1 = np.array([1.0, 0.0, gx]) / math.sqrt(1.0 + gx * gx)
    t2 = np.cross(n, t1)
    return np.array([t1 + t2 - mu * n, t1 - t2 - mu * n, -t1 + t2 - mu * n, -t1 - t2 - mu * n])


@njit(cache=True)
def trunk_response(Minv, h, J, Jdot_v, stance, leg_v, Psi, a0):
    """LegForceMpc.TrunkResponse's (Psi, a0) into Psi (6 x 12) and a0 (6), compiled: the trunk's
    [w_dot; v_dot] = Psi f + a0 under tau_leg = -J^T f - tau_g,leg + C_leg (the joints compensating
    their own h = C + G), the stance feet (`stance`, 4 flags) held, from M^-1 (nv x nv), h (nv),
    the feet's J (4 x 3 x nv) and Jdot v (4 x 3) and the legs' velocity indices (12): with J_c the
    held feet's rows, Lambda_c = (J_c M^-1 J_c^T)^-1 and the base's rows of
    P = M^-1 - M^-1 J_c^T Lambda_c J_c M^-1, Psi_i = -P[0:6, v_i] J_i[:, v_i]^T and
    a0 = P[0:6] (gen0 - h) - (M^-1 J_c^T Lambda_c Jdot_c v)[0:6], gen0 - h = [-h[0:6]; 0]."""
    nv = Minv.shape[0]
    held = np.flatnonzero(stance)
    m = 3 * held.size
    rhs = np.zeros(nv)
    rhs[0:6] = -h[0:6]
    Psi[:, :] = 0.0
    if m == 0:  # every foot in the air: gravity and the drift alone
        a0[:] = Minv[0:6] @ rhs
        return
    Jc, jdot_v = np.empty((m, nv)), np.empty(m)
    for k in range(held.size):
        Jc[3 * k:3 * k + 3] = J[held[k]]
        jdot_v[3 * k:3 * k + 3] = Jdot_v[held[k]]
    MinvJT = Minv @ Jc.T
    Lc = np.linalg.inv(Jc @ MinvJT)
    X = MinvJT[0:6] @ Lc  # 6 x m
    P6 = Minv[0:6] - X @ MinvJT.T
    for k in range(held.size):
        i = held[k]
        for r in range(6):
            for c in range(3):
                acc = 0.0
                for j in range(3):
                    v = leg_v[3 * i + j]
                    acc += P6[r, v] * J[i, c, v]
                Psi[r, 3 * i + c] = -acc
    a0[:] = P6 @ rhs - X @ jdot_v


@njit(cache=True)
def least_norm_forces(Psi, b, stance_count):
    """The forces (12) that give the trunk the acceleration b (6) at least norm, Psi^T (Psi Psi^T)^-1 b
    (Psi's swing columns are zero), or by the pseudo-inverse (rcond 1e-9) where two feet or fewer
    cannot give Psi Psi^T full rank; zero with every foot in the air."""
    if stance_count == 0:
        return np.zeros(Psi.shape[1])
    PPt = Psi @ Psi.T
    if stance_count > 2:
        return Psi.T @ np.linalg.solve(PPt, b)
    return Psi.T @ np.linalg.lstsq(PPt, b, rcond=1e-9)[0]


@njit(cache=True)
def torque_rows(J_leg, tau_g, tau_max, G, g):
    """Each foot's torque-limit rows of the leg MPC into rows 10 i + 4 .. 10 i + 9 of G (40 x 12) and
    g (40): -tau_max <= -J_i^T f_i - tau_g,i <= tau_max, from the legs' J_i (4 x 3 x 3, world, the
    leg's own joints), tau_g (12) and tau_max (12, N m)."""
    for i in range(J_leg.shape[0]):
        row = 10 * i + 4
        for r in range(3):
            for c in range(3):
                G[row + r, 3 * i + c] = -J_leg[i, c, r]
                G[row + 3 + r, 3 * i + c] = J_leg[i, c, r]
            g[row + r] = tau_max[3 * i + r] + tau_g[3 * i + r]
            g[row + 3 + r] = tau_max[3 * i + r] - tau_g[3 * i + r]


def WarmLegModel() -> None:
    """Loads (or compiles) this module's kernels on inputs of their types: the leg MPC calls this at
    construction, so that its first tick does not pay numba's load (tens of ms a process)."""
    J, Psi, a0 = np.zeros((4, 3, 6)), np.zeros((6, 12)), np.zeros(6)
    J[:, :, 3:6] = np.eye(3)
    trunk_response(np.eye(6), np.zeros(6), J, np.zeros((4, 3)), np.arange(4) == 0, np.arange(12) % 6, Psi, a0)
    least_norm_forces(np.ones((6, 12)), np.ones(6), 2)
    torque_rows(np.zeros((4, 3, 3)), np.zeros(12), np.ones(12), np.zeros((40, 12)), np.zeros(40))
