"""Any robot's legs as serial chains of three revolute joints, read from the plant's joints (their
origins, axes and the welds between them, hip offsets included), with the feet's kinematics and
J^T f compiled (numba, the `fast` extra; plain Python without it, the same results).

A leg from the floating body B to its foot point F: joint k (k = 0, 1, 2, trunk outwards) sits at
the fixed pose (R_k, p_k) from the previous joint's child side (B for k = 0; every weld between
them folded in), turns by q_k about its unit axis a_k (in its own parent-side frame), and the foot
point is p_F in the last joint's child-side frame:
    X_BF(q) = (R_0, p_0) Rot(a_0, q_0) (R_1, p_1) Rot(a_1, q_1) (R_2, p_2) Rot(a_2, q_2) p_F.
In world, with the floating base's q = [qw qx qy qz p_WB ...], v = [w_WB v_WB ...] (world):
    p_WF = p_WB + R_WB r,   v_WF = v_WB + w_WB x (R_WB r) + R_WB J q_dot,
    J = [z_k x (r - o_k)]  (r = p_BF, o_k and z_k joint k's origin and axis in B),
and the generalized force of a world force f at F is
    tau_base = [(p_WF - p_WB) x f; f],  tau_leg = (R_WB J)^T f.

A foot of radius rho (a sphere centred on F) meets the ground at its lowest point: the kinematics
report p_WF - rho e_z with the centre's velocity, and its force acts at the centre (the moment
arm rho of a horizontal force on the shank is left out: <= rho |f_xy|).

Layout of `chain` (4 x CHAIN_WIDTH per leg, LEG order): per joint k, R_k (9, row-major), p_k (3)
and a_k (3); then p_F (3) and rho (m). `qi`, `vi` (4 x 3, int): the joints' indices into q and v.
tests/test_serial_leg.py checks it against Drake's kinematics on the paper's robot, the B1 + Z1 and
the Go2 + Z1 to 1e-12.
"""

import hashlib
import math
from pathlib import Path

import numpy as np

try:  # numba is the `fast` extra; without it the kernels are plain Python (slow, same results)
    from numba import njit
except ImportError:  # pragma: no cover - exercised where numba is absent
    def njit(*args, **kwargs):
        return (lambda f: f) if not args or not callable(args[0]) else args[0]

JOINT_WIDTH = 15  # R (9), p (3), axis (3)
CHAIN_WIDTH = 3 * JOINT_WIDTH + 4  # the joints, p_F (3), the foot's radius
FIRST_ORIGIN = slice(9, 12)  # a chain row's first joint's origin in the trunk's frame (m): the hip


def FlushStaleCallers(*dispatchers, sources=()):
    """Empties numba's on-disk cache of compiled functions in other files that call these kernels
    (soil_kernel.soil_step, bekker_kernel.bekker_step) when this file changed since they were
    cached: numba invalidates a cache when the cached function's own file changes, not when a
    function it calls from another file does, and would run the old kinematics. A stamp of this
    file's SHA-256 beside each cache records what it was compiled against; `sources`: further files
    (paths) whose compiled functions the dispatchers call, in the same stamp."""
    sha = hashlib.sha256(Path(__file__).read_bytes())
    for source in sources:
        sha.update(Path(source).read_bytes())
    digest = sha.hexdigest()
    for dispatcher in dispatchers:
        cache = getattr(dispatcher, "_cache", None)
        folder = getattr(cache, "cache_path", None)
        if folder is None:  # without numba, or numba without caching: nothing is kept
            continue
        stamp = Path(folder) / f"{dispatcher.__name__}.serial_leg.sha256"
        try:
            if stamp.read_text() == digest:
                continue
        except OSError:
            pass
        cache.flush()
        try:
            stamp.write_text(digest)
        except OSError:  # a read-only install: the stamp is written by whoever can
            pass


def _Inverse(R, p):
    return R.T, -R.T @ p


def _Compose(A, B):
    (Ra, pa), (Rb, pb) = A, B
    return Ra @ Rb, pa + Ra @ pb


def _Pose(X):
    return np.array(X.rotation().matrix()), np.array(X.translation())


def ChainPath(plant, floating_body, joints, body, what: str = "leg") -> tuple:
    """(per joint [R (9), p (3), axis (3)] as one list, q indices, v indices, (R, p) of `body`'s
    frame in the last joint's child-side frame) of the revolute `joints` (names, trunk outwards)
    that lead from `floating_body` to `body` (Bodies); welds on the way are folded in. ValueError
    when the path holds another joint that moves, or not these (`what`: the chain's name in it)."""
    from pydrake.multibody.tree import JointIndex

    if not (floating_body.is_floating_base_body() and floating_body.floating_positions_start() == 0
            and floating_body.floating_velocities_start_in_v() == 0):
        raise ValueError(f"{floating_body.name()} is not the plant's free base at q[0:7], v[0:6] (the kernels' trunk)")
    by_child = {}
    for j in range(plant.num_joints()):
        joint = plant.get_joint(JointIndex(j))
        by_child[joint.child_body().index()] = joint
    path, at = [], body
    while at.index() != floating_body.index():
        joint = by_child.get(at.index())
        if joint is None or joint.parent_body().index() == at.index():
            raise ValueError(f"{body.name()} is not below {floating_body.name()} in the plant's tree")
        path.append(joint)
        at = joint.parent_body()
    path.reverse()
    moving = [j.name() for j in path if j.num_velocities() > 0]
    if moving != list(joints):
        raise ValueError(f"the path from {floating_body.name()} to {body.name()} moves at {moving}, "
                         f"not at the {what}'s joints {list(joints)}")
    row, qi, vi = [], [], []
    pending = (np.eye(3), np.zeros(3))
    for joint in path:
        X_PF = _Pose(joint.frame_on_parent().GetFixedPoseInBodyFrame())
        X_MC = _Inverse(*_Pose(joint.frame_on_child().GetFixedPoseInBodyFrame()))
        if joint.num_velocities() == 0:  # a weld: X_PC = X_PF X_FM X_MC
            pending = _Compose(_Compose(_Compose(pending, X_PF), _Pose(joint.X_FM())), X_MC)
            continue
        if joint.type_name() != "revolute":
            raise ValueError(f"{joint.name()} is a {joint.type_name()} joint: a {what}'s joints are revolute")
        R, p = _Compose(pending, X_PF)
        axis = np.asarray(joint.revolute_axis(), float)
        row += [*R.ravel(), *p, *(axis / np.linalg.norm(axis))]
        qi.append(joint.position_start())
        vi.append(joint.velocity_start())
        pending = X_MC
    return row, qi, vi, pending


def SerialLegChain(plant, floating_body, joints, foot_body, p_CF, radius: float = 0.0) -> tuple:
    """(chain row (CHAIN_WIDTH), q indices (3), v indices (3)) of the leg whose three revolute
    `joints` (names, trunk outwards) lead from `floating_body` (a Body) to the point p_CF (m) of
    `foot_body` (a Body), a foot of `radius` (m) centred there (ChainPath)."""
    row, qi, vi, (R, p) = ChainPath(plant, floating_body, joints, foot_body)
    row += list(p + R @ np.asarray(p_CF, float)) + [float(radius)]
    return np.array(row), qi, vi


def SerialChainArrays(plant, legs) -> tuple:
    """(chain (n x CHAIN_WIDTH), qi (n x 3), vi (n x 3)) of `legs`: (floating Body, joint names,
    foot Body, p_CF[, radius]) per leg."""
    rows = [SerialLegChain(plant, *leg) for leg in legs]
    return (np.array([r[0] for r in rows]), np.array([r[1] for r in rows], np.int64),
            np.array([r[2] for r in rows], np.int64))


def RobotLegs(plant, radii=None) -> list:
    """Any robot's legs in SerialChainArrays' form, read from its plant: the floating body, each
    leg's three joints (the first twelve actuators', LEG_NAMES order: the paper robot's and any
    robot spec's plant order them so, models.robots.loader), the body of its foot frame
    (models.robots.robot.foot_frame_name) and the frame's offset in it; each foot's sphere radius
    (m, LEG_NAMES order; a spec's `foot.radius`), None: point feet."""
    from locosoil.models.robots.robot import LEG_NAMES, N_LEG_ACTUATORS, floating_body, foot_frame_name

    joints = [plant.get_joint_actuator(a).joint().name() for a in plant.GetJointActuatorIndices()][:N_LEG_ACTUATORS]
    legs = []
    for i, leg in enumerate(LEG_NAMES):
        frame = plant.GetFrameByName(foot_frame_name(leg))
        legs.append((floating_body(plant), joints[3 * i:3 * i + 3], frame.body(),
                     frame.GetFixedPoseInBodyFrame().translation(), 0.0 if radii is None else float(radii[i])))
    return legs


def NominalFeet(plant) -> np.ndarray:
    """(4 x 2, m) the feet's nominal points under the trunk (Raibert's "under the hip"): x, y of each
    foot point (LEG_NAMES order) in the floating body's frame with the leg's joints at zero (the
    leg straight: the hip's origin plus the links' fixed offsets, a Unitree thigh's lateral one).
    The paper robot's are its hips, exactly, whatever its link lengths (a model error's too)."""
    from locosoil.models.robots.robot import LEG_NAMES, actuated_joint_indices, floating_body, foot_frame_name

    ctx = plant.CreateDefaultContext()
    q = plant.GetPositions(ctx)
    q[actuated_joint_indices(plant)[0][:3 * len(LEG_NAMES)]] = 0.0
    plant.SetPositions(ctx, q)
    body = floating_body(plant).body_frame()
    return np.array([plant.GetFrameByName(foot_frame_name(leg)).CalcPose(ctx, body).translation()[0:2]
                     for leg in LEG_NAMES])


def StandingFeet(plant) -> np.ndarray:
    """(4 x 2, m) where the feet stand under the trunk: x, y of each foot point (LEG_NAMES order) in
    the floating body's frame in the plant's default (standing) pose, rounded to 1 nm. The paper
    robot's are its hips (its standing pose puts each foot under its hip, to 1e-16); a Go2's SRDF
    stance is 2 cm wider than its legs hanging straight (NominalFeet)."""
    from locosoil.models.robots.robot import LEG_NAMES, floating_body, foot_frame_name

    ctx = plant.CreateDefaultContext()
    body = floating_body(plant).body_frame()
    return np.array([np.round(plant.GetFrameByName(foot_frame_name(leg)).CalcPose(ctx, body).translation()[0:2], 9)
                     for leg in LEG_NAMES])


@njit(cache=True)
def _leg_point(x, chain, qi, i, o, z):
    """r = p_BF of leg i (returned as 3 floats), the joints' origins o (3 x 3) and axes z (3 x 3)
    in B. Scalar arithmetic: numba's small matrix products cost ~10x more."""
    # Rc (row-major c00..c22), pc: the frame after the previous joint, in B.
    c00, c01, c02, c10, c11, c12, c20, c21, c22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    px, py, pz = 0.0, 0.0, 0.0
    for k in range(3):
        b = JOINT_WIDTH * k
        m = chain[i]
        k00, k01, k02, k10, k11, k12, k20, k21, k22 = (m[b], m[b + 1], m[b + 2], m[b + 3], m[b + 4], m[b + 5],
                                                         m[b + 6], m[b + 7], m[b + 8])
        lx, ly, lz = m[b + 9], m[b + 10], m[b + 11]
        ax, ay, az = m[b + 12], m[b + 13], m[b + 14]
        px, py, pz = (px + c00 * lx + c01 * ly + c02 * lz, py + c10 * lx + c11 * ly + c12 * lz,
                      pz + c20 * lx + c21 * ly + c22 * lz)
        # RF = Rc Rk
        f00 = c00 * k00 + c01 * k10 + c02 * k20
        f01 = c00 * k01 + c01 * k11 + c02 * k21
        f02 = c00 * k02 + c01 * k12 + c02 * k22
        f10 = c10 * k00 + c11 * k10 + c12 * k20
        f11 = c10 * k01 + c11 * k11 + c12 * k21
        f12 = c10 * k02 + c11 * k12 + c12 * k22
        f20 = c20 * k00 + c21 * k10 + c22 * k20
        f21 = c20 * k01 + c21 * k11 + c22 * k21
        f22 = c20 * k02 + c21 * k12 + c22 * k22
        o[k, 0], o[k, 1], o[k, 2] = px, py, pz
        z[k, 0] = f00 * ax + f01 * ay + f02 * az
        z[k, 1] = f10 * ax + f11 * ay + f12 * az
        z[k, 2] = f20 * ax + f21 * ay + f22 * az
        q = x[qi[i, k]]
        c, s = math.cos(q), math.sin(q)
        t = 1.0 - c
        r00, r01, r02 = c + ax * ax * t, ax * ay * t - az * s, ax * az * t + ay * s
        r10, r11, r12 = ay * ax * t + az * s, c + ay * ay * t, ay * az * t - ax * s
        r20, r21, r22 = az * ax * t - ay * s, az * ay * t + ax * s, c + az * az * t
        # Rc = RF Rot(a, q)
        c00, c01, c02 = (f00 * r00 + f01 * r10 + f02 * r20, f00 * r01 + f01 * r11 + f02 * r21,
                         f00 * r02 + f01 * r12 + f02 * r22)
        c10, c11, c12 = (f10 * r00 + f11 * r10 + f12 * r20, f10 * r01 + f11 * r11 + f12 * r21,
                         f10 * r02 + f11 * r12 + f12 * r22)
        c20, c21, c22 = (f20 * r00 + f21 * r10 + f22 * r20, f20 * r01 + f21 * r11 + f22 * r21,
                         f20 * r02 + f21 * r12 + f22 * r22)
    e = 3 * JOINT_WIDTH
    fx, fy, fz = chain[i, e], chain[i, e + 1], chain[i, e + 2]
    return (px + c00 * fx + c01 * fy + c02 * fz, py + c10 * fx + c11 * fy + c12 * fz,
            pz + c20 * fx + c21 * fy + c22 * fz)


@njit(cache=True)
def trunk_rotation(x):
    """R_WB (3 x 3) from the floating base's quaternion x[0:4] (not necessarily unit)."""
    qw, qx, qy, qz = x[0], x[1], x[2], x[3]
    s = 1.0 / (qw * qw + qx * qx + qy * qy + qz * qz)
    R = np.empty((3, 3))
    R[0, 0] = 1.0 - 2.0 * s * (qy * qy + qz * qz)
    R[0, 1] = 2.0 * s * (qx * qy - qw * qz)
    R[0, 2] = 2.0 * s * (qx * qz + qw * qy)
    R[1, 0] = 2.0 * s * (qx * qy + qw * qz)
    R[1, 1] = 1.0 - 2.0 * s * (qx * qx + qz * qz)
    R[1, 2] = 2.0 * s * (qy * qz - qw * qx)
    R[2, 0] = 2.0 * s * (qx * qz - qw * qy)
    R[2, 1] = 2.0 * s * (qy * qz + qw * qx)
    R[2, 2] = 1.0 - 2.0 * s * (qx * qx + qy * qy)
    return R


@njit(cache=True)
def leg_jacobian_body(x, chain, qi, i, J):
    """r = p_BF (3 floats) of leg i, and J = d r / d q_leg (3 x 3, written), in the floating body's frame."""
    o = np.empty((3, 3))
    z = np.empty((3, 3))
    r0, r1, r2 = _leg_point(x, chain, qi, i, o, z)
    for k in range(3):
        dx, dy, dz = r0 - o[k, 0], r1 - o[k, 1], r2 - o[k, 2]
        J[0, k] = z[k, 1] * dz - z[k, 2] * dy
        J[1, k] = z[k, 2] * dx - z[k, 0] * dz
        J[2, k] = z[k, 0] * dy - z[k, 1] * dx
    return r0, r1, r2


@njit(cache=True)
def serial_foot_kinematics(x, nq, chain, qi, vi, out):
    """p_WF (the foot's lowest point) and v_WF (its centre's velocity) of each leg's foot into
    out[:, 3:6] and out[:, 6:9]; returns R_WB."""
    R = trunk_rotation(x)
    wx, wy, wz = x[nq], x[nq + 1], x[nq + 2]
    J = np.empty((3, 3))
    for i in range(chain.shape[0]):
        r0, r1, r2 = leg_jacobian_body(x, chain, qi, i, J)
        o0 = R[0, 0] * r0 + R[0, 1] * r1 + R[0, 2] * r2
        o1 = R[1, 0] * r0 + R[1, 1] * r1 + R[1, 2] * r2
        o2 = R[2, 0] * r0 + R[2, 1] * r1 + R[2, 2] * r2
        q0, q1, q2 = x[nq + vi[i, 0]], x[nq + vi[i, 1]], x[nq + vi[i, 2]]
        b0 = J[0, 0] * q0 + J[0, 1] * q1 + J[0, 2] * q2
        b1 = J[1, 0] * q0 + J[1, 1] * q1 + J[1, 2] * q2
        b2 = J[2, 0] * q0 + J[2, 1] * q1 + J[2, 2] * q2
        out[i, 3], out[i, 4], out[i, 5] = x[4] + o0, x[5] + o1, x[6] + o2 - chain[i, CHAIN_WIDTH - 1]
        out[i, 6] = x[nq + 3] + wy * o2 - wz * o1 + R[0, 0] * b0 + R[0, 1] * b1 + R[0, 2] * b2
        out[i, 7] = x[nq + 4] + wz * o0 - wx * o2 + R[1, 0] * b0 + R[1, 1] * b1 + R[1, 2] * b2
        out[i, 8] = x[nq + 5] + wx * o1 - wy * o0 + R[2, 0] * b0 + R[2, 1] * b1 + R[2, 2] * b2
    return R


@njit(cache=True)
def serial_generalized_force(x, nq, chain, qi, vi, R, out, tau):
    """tau = sum_i J_i^T f_i for the world forces f_i = out[i, 0:3] at the feet's centres (out[i, 3:6]
    raised by the radius)."""
    for j in range(tau.shape[0]):
        tau[j] = 0.0
    J = np.empty((3, 3))
    for i in range(chain.shape[0]):
        f0, f1, f2 = out[i, 0], out[i, 1], out[i, 2]
        if f0 == 0.0 and f1 == 0.0 and f2 == 0.0:
            continue
        r0, r1, r2 = out[i, 3] - x[4], out[i, 4] - x[5], out[i, 5] + chain[i, CHAIN_WIDTH - 1] - x[6]  # the centre
        tau[0] += r1 * f2 - r2 * f1  # (p_WF - p_WB) x f, on w_WB
        tau[1] += r2 * f0 - r0 * f2
        tau[2] += r0 * f1 - r1 * f0
        tau[3] += f0
        tau[4] += f1
        tau[5] += f2
        leg_jacobian_body(x, chain, qi, i, J)
        # (R_WB J)^T f = J^T (R_WB^T f)
        g0 = R[0, 0] * f0 + R[1, 0] * f1 + R[2, 0] * f2
        g1 = R[0, 1] * f0 + R[1, 1] * f1 + R[2, 1] * f2
        g2 = R[0, 2] * f0 + R[1, 2] * f1 + R[2, 2] * f2
        for c in range(3):
            tau[vi[i, c]] += J[0, c] * g0 + J[1, c] * g1 + J[2, c] * g2


@njit(cache=True)
def serial_leg_jacobians_world(x, chain, qi, R, out):
    """out[i] = R_WB J_i (3 x 3): each leg's foot translational Jacobian w.r.t. its three joints'
    rates, in world axes, the trunk held (R: R_WB)."""
    J = np.empty((3, 3))
    for i in range(chain.shape[0]):
        leg_jacobian_body(x, chain, qi, i, J)
        for r in range(3):
            for c in range(3):
                out[i, r, c] = R[r, 0] * J[0, c] + R[r, 1] * J[1, c] + R[r, 2] * J[2, c]
