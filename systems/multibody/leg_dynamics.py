"""The legs' rows of the robot's inverse dynamics, compiled: [M(q) v_dot + C(q, v) v - tau_g(q) + D v] on
each leg's three joints, by the recursive Newton-Euler algorithm over the leg's serial chain
(systems/multibody/serial_leg's layout), numba (the `fast` extra; plain Python without it, the
same results).

A leg's rows hold only the motion of the bodies outboard of its joints (what a joint transmits is
the force that moves what hangs below it), so they need the trunk's motion and the leg's own, not
the rest of the robot: per leg, from the floating body B (R_WB, p_WB, w_WB, v_WB and their rates
from v_dot), outwards over link k = 0, 1, 2 (the bodies welded to joint k's child, frame M_k at the
joint's origin o_k, axis z_k in world)
    w_k = w_(k-1) + z_k qd_k,   w_dot_k = w_dot_(k-1) + z_k qdd_k + w_(k-1) x z_k qd_k,
    a_k = a_(k-1) + w_dot_(k-1) x r + w_(k-1) x (w_(k-1) x r),   r = o_k - o_(k-1),
and inwards, with link k's mass m_k, centre c_k (r_c = c_k - o_k) and central inertia I_k (world),
    f_k = m_k (a_k + w_dot_k x r_c + w_k x (w_k x r_c)),   n_k = I_k w_dot_k + w_k x I_k w_k,
    F_k = f_k + F_(k+1),   N_k = n_k + r_c x f_k + N_(k+1) + (o_(k+1) - o_k) x F_(k+1),
    tau_k = z_k . N_k + J_r,k qdd_k + D_k qd_k   (J_r the actuator's reflected inertia, rotor x
    gear^2; D_k the joint's viscous damping, a force element of Drake's, as its inverse dynamics
    with the plant's force elements has it).
Gravity enters as the world accelerating upwards: the trunk's origin's acceleration is v_dot's
less the gravity vector, which moves every body of the tree by the same -g (the generalized
gravity force is M times that acceleration). Drake's CalcInverseDynamics with the gravity field's
forces is the reference: tests/test_serial_leg.py compares them to 1e-9 on the paper's robot (also
with rotor inertia and joint damping on its legs), the B1 + Z1 and the Go2 + Z1. ~7 us for four legs, against ~40 us for the plant's whole pass from
Python (systems/estimation/foot_force_observer.py's per-step right-hand side).
"""

import math

import numpy as np

from locosoil.systems.multibody.serial_leg import JOINT_WIDTH, FlushStaleCallers, trunk_rotation

try:  # numba is the `fast` extra; without it the kernel is plain Python (slow, same results)
    from numba import njit
except ImportError:  # pragma: no cover - exercised where numba is absent
    def njit(*args, **kwargs):
        return (lambda f: f) if not args or not callable(args[0]) else args[0]

LINK_WIDTH = 13  # m (kg), c (3, m, in M_k), I about c (9, kg m^2, in M_k, row-major)


def _WeldedBodies(plant, body) -> tuple:
    """(the indices of `body` and of every body welded below it (through joints that do not move),
    the names of the moving joints below them)."""
    from pydrake.multibody.tree import JointIndex

    joints = [plant.get_joint(JointIndex(j)) for j in range(plant.num_joints())]
    out, moving, todo = [], [], [body.index()]
    while todo:
        b = todo.pop()
        out.append(b)
        for j in joints:
            if j.parent_body().index() == b:
                (moving.append(j.name()) if j.num_velocities() > 0 else todo.append(j.child_body().index()))
    return out, moving


def LegInertias(plant, legs) -> tuple:
    """(inertia (n x 3 x LINK_WIDTH), joint_terms (n x 3 x 2)) of `legs` (serial_leg.RobotLegs'
    form): per leg and joint k, the mass, centre and central inertia of the bodies welded to the
    joint's child, in the joint's child frame M_k (the frame the chain's next pose is taken from),
    and the joint's [reflected inertia of its actuator (kg m^2, 0 without one), viscous damping
    (N m s/rad)]. ValueError where a leg's link carries a moving joint beside the chain (a toe):
    its rows would be silently wrong."""
    ctx = plant.CreateDefaultContext()
    reflected_by_joint = {}
    for a in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(a)
        reflected_by_joint[actuator.joint().index()] = float(actuator.default_reflected_inertia())
    inertia, terms = np.zeros((len(legs), 3, LINK_WIDTH)), np.zeros((len(legs), 3, 2))
    for i, leg in enumerate(legs):
        for k, name in enumerate(leg[1]):
            joint = plant.GetJointByName(name)
            frame = joint.frame_on_child()
            bodies, moving = _WeldedBodies(plant, joint.child_body())
            extra = sorted(set(moving) - set(leg[1][k + 1:k + 2]))
            if extra:
                raise ValueError(f"the leg link after {name} carries the moving joint(s) {extra} beside the leg's "
                                 "chain: the legs' dynamics take serial chains of three joints only")
            M = plant.CalcSpatialInertia(ctx, frame, bodies)
            m, c = M.get_mass(), np.asarray(M.get_com())
            I_o = M.CalcRotationalInertia().CopyToFullMatrix3()  # about M_k's origin
            I_c = I_o - m * (float(c @ c) * np.eye(3) - np.outer(c, c))  # parallel axes, to the centre
            inertia[i, k] = np.concatenate([[m], c, I_c.ravel()])
            terms[i, k] = reflected_by_joint.get(joint.index(), 0.0), float(joint.default_damping())
    return inertia, terms


@njit(cache=True)
def _cross(a, b, out):
    """out = a x b (3-vectors; out may not alias a or b)."""
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True)
def _matvec(R, v, out):
    """out = R v (3 x 3 by 3; plain loops: numba's small matrix products call BLAS, ~10x slower)."""
    for r in range(3):
        out[r] = R[r, 0] * v[0] + R[r, 1] * v[1] + R[r, 2] * v[2]


@njit(cache=True)
def _matmul(A, B, out):
    for r in range(3):
        for c in range(3):
            out[r, c] = A[r, 0] * B[0, c] + A[r, 1] * B[1, c] + A[r, 2] * B[2, c]


@njit(cache=True)
def _axis_rotation(a, q, R):
    """R = Rot(a, q) (3 x 3) about the unit axis a."""
    c, s = math.cos(q), math.sin(q)
    t = 1.0 - c
    R[0, 0], R[0, 1], R[0, 2] = c + a[0] * a[0] * t, a[0] * a[1] * t - a[2] * s, a[0] * a[2] * t + a[1] * s
    R[1, 0], R[1, 1], R[1, 2] = a[1] * a[0] * t + a[2] * s, c + a[1] * a[1] * t, a[1] * a[2] * t - a[0] * s
    R[2, 0], R[2, 1], R[2, 2] = a[2] * a[0] * t - a[1] * s, a[2] * a[1] * t + a[0] * s, c + a[2] * a[2] * t


@njit(cache=True)
def leg_inverse_dynamics(x, vdot, nq, chain, qi, vi, inertia, joint_terms, gravity, rhs):
    """rhs[vi[i, k]] = [M v_dot + C v - tau_g + D v] on each leg joint (N m) at state x (q, v; the
    quaternion need not be unit) and generalized acceleration v_dot (nv), under `gravity` (3,
    m/s^2, world); joint_terms: LegInertias'; the other rows of rhs are left as they are. See the
    module docstring."""
    R_WB = trunk_rotation(x)
    # per link k = 0..2 and the trunk at 3: R_WM, origin, axis, w, w_dot, a (world)
    R = np.empty((4, 3, 3))
    o, z, w, dw, a = np.empty((4, 3)), np.empty((3, 3)), np.empty((4, 3)), np.empty((4, 3)), np.empty((4, 3))
    RF, Rq, Rk, Ic, IW = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    r, t1, t2, rc, f, nk, F, N, lever = (np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3),
                                         np.empty(3), np.empty(3), np.empty(3), np.empty(3))
    for i in range(chain.shape[0]):
        R[3] = R_WB
        for c in range(3):
            o[3, c], w[3, c], dw[3, c] = x[4 + c], x[nq + c], vdot[c]
            a[3, c] = vdot[3 + c] - gravity[c]
        p = 3  # the link before: the trunk
        for k in range(3):
            b = JOINT_WIDTH * k
            for rr in range(3):
                for c in range(3):
                    Rk[rr, c] = chain[i, b + 3 * rr + c]
            _matvec(R[p], chain[i, b + 9:b + 12], r)  # o_k - o_(k-1), world
            _matmul(R[p], Rk, RF)
            _matvec(RF, chain[i, b + 12:b + 15], z[k])
            qd, qdd = x[nq + vi[i, k]], vdot[vi[i, k]]
            _cross(w[p], r, t1)
            _cross(w[p], t1, t2)
            _cross(dw[p], r, t1)
            for c in range(3):
                a[k, c] = a[p, c] + t1[c] + t2[c]
            _cross(w[p], z[k], t1)
            for c in range(3):
                dw[k, c] = dw[p, c] + z[k, c] * qdd + t1[c] * qd
                w[k, c] = w[p, c] + z[k, c] * qd
                o[k, c] = o[p, c] + r[c]
            _axis_rotation(chain[i, b + 12:b + 15], x[qi[i, k]], Rq)
            _matmul(RF, Rq, R[k])
            p = k
        F[:] = 0.0  # what link k + 1 and below take, and its moment about o_(k+1)
        N[:] = 0.0
        for k in range(2, -1, -1):
            m = inertia[i, k, 0]
            _matvec(R[k], inertia[i, k, 1:4], rc)
            for rr in range(3):
                for c in range(3):
                    Ic[rr, c] = inertia[i, k, 4 + 3 * rr + c]
            _matmul(R[k], Ic, RF)
            for rr in range(3):  # I_W = R I R^T
                for c in range(3):
                    IW[rr, c] = RF[rr, 0] * R[k, c, 0] + RF[rr, 1] * R[k, c, 1] + RF[rr, 2] * R[k, c, 2]
            _cross(w[k], rc, t1)
            _cross(w[k], t1, t2)
            _cross(dw[k], rc, t1)
            for c in range(3):
                f[c] = m * (a[k, c] + t1[c] + t2[c])
            _matvec(IW, w[k], t1)
            _cross(w[k], t1, t2)
            _matvec(IW, dw[k], t1)
            for c in range(3):
                nk[c] = t1[c] + t2[c]
                lever[c] = o[k + 1, c] - o[k, c] if k < 2 else 0.0
            _cross(rc, f, t1)
            _cross(lever, F, t2)
            for c in range(3):
                N[c] = nk[c] + t1[c] + N[c] + t2[c]
                F[c] = f[c] + F[c]
            j = vi[i, k]
            rhs[j] = (z[k, 0] * N[0] + z[k, 1] * N[1] + z[k, 2] * N[2] + joint_terms[i, k, 0] * vdot[j]
                      + joint_terms[i, k, 1] * x[nq + j])


@njit(cache=True)
def leg_residual(x_prev, x, u, h, nq, chain, qi, vi, inertia, joint_terms, gravity, B_legs, rhs):
    """rhs (nv, zeroed here) = [M v_dot + C v - tau_g + D v - B u] on the legs' rows over the step from
    x_prev to x (h s) under actuation u: the dynamics at the step's midpoint (its quaternion
    normalized), v_dot = (v - v_prev) / h; B_legs: the legs' rows of B in vi's order (12 x na)."""
    nv = len(x) - nq
    mid = 0.5 * (x_prev + x)
    s = 1.0 / math.sqrt(mid[0] * mid[0] + mid[1] * mid[1] + mid[2] * mid[2] + mid[3] * mid[3])
    for c in range(4):
        mid[c] *= s
    vdot = np.empty(nv)
    for j in range(nv):
        vdot[j] = (x[nq + j] - x_prev[nq + j]) / h
        rhs[j] = 0.0
    leg_inverse_dynamics(mid, vdot, nq, chain, qi, vi, inertia, joint_terms, gravity, rhs)
    for i in range(vi.shape[0]):
        for k in range(3):
            row, b = vi[i, k], 3 * i + k
            acc = 0.0
            for c in range(len(u)):
                acc += B_legs[b, c] * u[c]
            rhs[row] -= acc


FlushStaleCallers(leg_inverse_dynamics, leg_residual)  # its cache holds serial_leg's trunk_rotation
