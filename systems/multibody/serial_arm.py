"""Any robot's arm as a serial chain of revolute joints from the floating body B to its end
effector E, read from the plant (serial_leg.ChainPath: the joints' origins, axes and the welds
between them), with E's pose, spatial velocity and the arm's world Jacobian compiled (numba, the
`fast` extra; plain Python without it, the same results). The 1 kHz gripper impedance reads it in
place of the plant's own kinematics (SetPositionsAndVelocities, CalcPoseInWorld and a Jacobian:
~25 us a call from Python, a tenth of that here).

Joint k (k = 0..n-1, trunk outwards) sits at the fixed pose (R_k, p_k) from the previous joint's
child side (B for k = 0), turns by q_k about its unit axis a_k, and E is the fixed pose
(R_E, p_E) in the last joint's child-side frame:
    X_BE(q) = (R_0, p_0) Rot(a_0, q_0) ... (R_n-1, p_n-1) Rot(a_n-1, q_n-1) (R_E, p_E).
In world, with the floating base's q = [qw qx qy qz p_WB ...] and v = [w_WB v_WB ...] (world),
o_k, z_k joint k's origin and axis (world):
    w_WE = w_WB + sum_k z_k qd_k,   v_WE = v_WB + w_WB x (p_WE - p_WB) + sum_k z_k x (p_WE - o_k) qd_k,
the Jacobian's column k: [z_k x (p_WE - o_k); z_k] (translational rows first).

Layout of `chain` (1-D): per joint R_k (9, row-major), p_k (3), a_k (3); then R_E (9) and p_E (3).
tests/test_serial_arm.py checks it against Drake's kinematics on the built-in robots to 1e-12.
"""

import math

import numpy as np

from locosoil.systems.multibody.serial_leg import JOINT_WIDTH, ChainPath, FlushStaleCallers, trunk_rotation

try:  # numba is the `fast` extra; without it the kernel is plain Python (slow, same results)
    from numba import njit
except ImportError:  # pragma: no cover - exercised where numba is absent
    def njit(*args, **kwargs):
        return (lambda f: f) if not args or not callable(args[0]) else args[0]


def SerialArmChain(plant, floating_body, joints, frame) -> tuple:
    """(chain (1-D, the module docstring's layout), q indices, v indices (int arrays)) of the arm
    whose revolute `joints` (names, trunk outwards) lead from `floating_body` (a Body) to the Frame
    `frame` (its body and its fixed pose in it); ValueError as serial_leg.ChainPath."""
    row, qi, vi, (R, p) = ChainPath(plant, floating_body, joints, frame.body(), "arm")
    X_CE = frame.GetFixedPoseInBodyFrame()
    R_CE, p_CE = np.array(X_CE.rotation().matrix()), np.array(X_CE.translation())
    row += [*(R @ R_CE).ravel(), *(p + R @ p_CE)]
    return np.array(row), np.array(qi, np.int64), np.array(vi, np.int64)


@njit(cache=True)
def arm_kinematics(x, nq, chain, qi, vi, R_WE, p_WE, V_WE, J):
    """At plant state x, into the given arrays: R_WE (3 x 3), p_WE (3, m), V_WE (6: [v; w] world,
    m/s and rad/s) and J (6 x n: [translational; angular] rows, world, w.r.t. the arm's joint
    rates, the trunk held)."""
    n = qi.shape[0]
    R_WB = trunk_rotation(x)
    C = np.eye(3)  # the frame after the previous joint, in B
    pc = np.zeros(3)
    o = np.empty((n, 3))  # the joints' origins and axes, in B
    z = np.empty((n, 3))
    Rk = np.empty((3, 3))
    F = np.empty((3, 3))
    Rot = np.empty((3, 3))
    for k in range(n):
        b = JOINT_WIDTH * k
        for r in range(3):
            for c in range(3):
                Rk[r, c] = chain[b + 3 * r + c]
        lx, ly, lz = chain[b + 9], chain[b + 10], chain[b + 11]
        ax, ay, az = chain[b + 12], chain[b + 13], chain[b + 14]
        for r in range(3):
            pc[r] += C[r, 0] * lx + C[r, 1] * ly + C[r, 2] * lz
        for r in range(3):
            for c in range(3):
                F[r, c] = C[r, 0] * Rk[0, c] + C[r, 1] * Rk[1, c] + C[r, 2] * Rk[2, c]
        for r in range(3):
            o[k, r] = pc[r]
            z[k, r] = F[r, 0] * ax + F[r, 1] * ay + F[r, 2] * az
        q = x[qi[k]]
        cq, sq = math.cos(q), math.sin(q)
        t = 1.0 - cq
        Rot[0, 0], Rot[0, 1], Rot[0, 2] = cq + ax * ax * t, ax * ay * t - az * sq, ax * az * t + ay * sq
        Rot[1, 0], Rot[1, 1], Rot[1, 2] = ay * ax * t + az * sq, cq + ay * ay * t, ay * az * t - ax * sq
        Rot[2, 0], Rot[2, 1], Rot[2, 2] = az * ax * t - ay * sq, az * ay * t + ax * sq, cq + az * az * t
        for r in range(3):
            for c in range(3):
                C[r, c] = F[r, 0] * Rot[0, c] + F[r, 1] * Rot[1, c] + F[r, 2] * Rot[2, c]
    e = JOINT_WIDTH * n
    R_BE = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            R_BE[r, c] = C[r, 0] * chain[e + c] + C[r, 1] * chain[e + 3 + c] + C[r, 2] * chain[e + 6 + c]
    p_BE = np.empty(3)
    for r in range(3):
        p_BE[r] = pc[r] + C[r, 0] * chain[e + 9] + C[r, 1] * chain[e + 10] + C[r, 2] * chain[e + 11]
    r_W = np.empty(3)  # p_WE - p_WB
    for r in range(3):
        r_W[r] = R_WB[r, 0] * p_BE[0] + R_WB[r, 1] * p_BE[1] + R_WB[r, 2] * p_BE[2]
        p_WE[r] = x[4 + r] + r_W[r]
        for c in range(3):
            R_WE[r, c] = R_WB[r, 0] * R_BE[0, c] + R_WB[r, 1] * R_BE[1, c] + R_WB[r, 2] * R_BE[2, c]
    wx, wy, wz = x[nq], x[nq + 1], x[nq + 2]
    V_WE[0] = x[nq + 3] + wy * r_W[2] - wz * r_W[1]
    V_WE[1] = x[nq + 4] + wz * r_W[0] - wx * r_W[2]
    V_WE[2] = x[nq + 5] + wx * r_W[1] - wy * r_W[0]
    V_WE[3], V_WE[4], V_WE[5] = wx, wy, wz
    for k in range(n):
        zw = np.empty(3)
        d = np.empty(3)  # p_WE - o_k, world
        for r in range(3):
            zw[r] = R_WB[r, 0] * z[k, 0] + R_WB[r, 1] * z[k, 1] + R_WB[r, 2] * z[k, 2]
            d[r] = r_W[r] - (R_WB[r, 0] * o[k, 0] + R_WB[r, 1] * o[k, 1] + R_WB[r, 2] * o[k, 2])
        J[0, k] = zw[1] * d[2] - zw[2] * d[1]
        J[1, k] = zw[2] * d[0] - zw[0] * d[2]
        J[2, k] = zw[0] * d[1] - zw[1] * d[0]
        J[3, k], J[4, k], J[5, k] = zw[0], zw[1], zw[2]
        qd = x[nq + vi[k]]
        for r in range(6):
            V_WE[r] += J[r, k] * qd


FlushStaleCallers(arm_kinematics)  # its cache holds serial_leg's trunk_rotation
