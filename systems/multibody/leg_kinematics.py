"""The legs' forward kinematics in plain floats: the feet's world positions and velocities
from the plant state, ~1 us per foot (Drake's per-foot Eval calls cost ~4 us). The hot path of
SoilContactForce; checked against Drake's kinematics to 1e-12 in tests/test_soil_system.py.
"""

import math

import numpy as np
from pydrake.math import RotationMatrix

from locosoil.models.robots.robot import foot_frame_name, leg_joint_name


class LegChain:
    """One leg's kinematics in plain floats: hip_roll (x) at p_BH, hip_pitch (y), thigh of
    length l1 along -z, knee (y), shank of length l2 along -z to the foot (models.robots.robot)."""

    def __init__(self, plant, leg: str):
        roll, pitch, knee = (plant.GetJointByName(leg_joint_name(leg, j)) for j in ("hip_roll", "hip_pitch", "knee"))
        foot = plant.GetFrameByName(foot_frame_name(leg))
        self.p_BH = roll.frame_on_parent().GetFixedPoseInBodyFrame().translation().tolist()
        p_knee = knee.frame_on_parent().GetFixedPoseInBodyFrame().translation()
        p_foot = foot.GetFixedPoseInBodyFrame().translation()
        axes = [j.revolute_axis().tolist() for j in (roll, pitch, knee)]
        ok = (axes == [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0]]
              and np.allclose(pitch.frame_on_parent().GetFixedPoseInBodyFrame().translation(), 0.0)
              and np.allclose(p_knee[:2], 0.0) and np.allclose(p_foot[:2], 0.0)
              and all(f.GetFixedPoseInBodyFrame().rotation().IsExactlyIdentity()
                      for f in (roll.frame_on_parent(), pitch.frame_on_parent(), knee.frame_on_parent(), foot)))
        if not ok:
            raise ValueError(f"{leg}: SoilContactForce's foot kinematics expect the locosoil leg chain")
        self.l1, self.l2 = -float(p_knee[2]), -float(p_foot[2])
        self.qi = [j.position_start() for j in (roll, pitch, knee)]
        self.vi = [j.velocity_start() for j in (roll, pitch, knee)]


def foot_kinematics(chains, x: list, nq: int, sin=math.sin, cos=math.cos):
    """(p_WF, v_WF) of each foot (lists of [x, y, z], m and m/s) from the plant state x (a list),
    the trunk being the floating base: q = [qw qx qy qz p_WB, ...], v = [w_WB v_WB, ...] (world).
    Plain floats: about 1 us per foot (Drake's per-foot Eval calls cost ~4 us). With
    pydrake.math's sin and cos it runs on AutoDiffXd as well."""
    qw, qx, qy, qz = x[0], x[1], x[2], x[3]
    s = 1.0 / (qw * qw + qx * qx + qy * qy + qz * qz)
    r00 = 1.0 - 2.0 * s * (qy * qy + qz * qz)
    r01 = 2.0 * s * (qx * qy - qw * qz)
    r02 = 2.0 * s * (qx * qz + qw * qy)
    r10 = 2.0 * s * (qx * qy + qw * qz)
    r11 = 1.0 - 2.0 * s * (qx * qx + qz * qz)
    r12 = 2.0 * s * (qy * qz - qw * qx)
    r20 = 2.0 * s * (qx * qz - qw * qy)
    r21 = 2.0 * s * (qy * qz + qw * qx)
    r22 = 1.0 - 2.0 * s * (qx * qx + qy * qy)
    px, py, pz = x[4], x[5], x[6]
    wx, wy, wz = x[nq], x[nq + 1], x[nq + 2]
    vx, vy, vz = x[nq + 3], x[nq + 4], x[nq + 5]
    P, U = [], []
    for c in chains:
        qr, qa, qk = x[c.qi[0]], x[c.qi[1]], x[c.qi[2]]
        dr, da, dk = x[nq + c.vi[0]], x[nq + c.vi[1]], x[nq + c.vi[2]]
        b = qa + qk
        sa, ca, sb, cb = sin(qa), cos(qa), sin(b), cos(b)
        sr, cr = sin(qr), cos(qr)
        sx = -c.l1 * sa - c.l2 * sb  # foot from the hip in the rolled frame (y = 0)
        sz = -c.l1 * ca - c.l2 * cb
        dsx = sz * da - c.l2 * cb * dk
        dsz = -sx * da + c.l2 * sb * dk
        # p_BF - p_BH = R_x(qr) (sx, 0, sz), and its rate.
        bx, by, bz = sx, -sr * sz, cr * sz
        dbx, dby, dbz = dsx, -cr * dr * sz - sr * dsz, -sr * dr * sz + cr * dsz
        bx += c.p_BH[0]
        by += c.p_BH[1]
        bz += c.p_BH[2]
        ox = r00 * bx + r01 * by + r02 * bz  # p_BF in world axes
        oy = r10 * bx + r11 * by + r12 * bz
        oz = r20 * bx + r21 * by + r22 * bz
        P.append([px + ox, py + oy, pz + oz])
        U.append([
            vx + wy * oz - wz * oy + r00 * dbx + r01 * dby + r02 * dbz,
            vy + wz * ox - wx * oz + r10 * dbx + r11 * dby + r12 * dbz,
            vz + wx * oy - wy * ox + r20 * dbx + r21 * dby + r22 * dbz,
        ])
    return P, U


def rotation_from_quaternion(q) -> np.ndarray:
    """R (3 x 3) of a quaternion (w, x, y, z), normalized here (in plain floats: numpy's scalar
    arithmetic costs ~10x more, and this runs several times a plant step while walking)."""
    w, x, y, z = q.tolist() if isinstance(q, np.ndarray) else (float(v) for v in q)  # tolist: 2.6 us less
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def skew(u) -> np.ndarray:
    """[u]x: skew(u) @ v = u x v."""
    return np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])


def exp_so3(phi) -> np.ndarray:
    """Rodrigues: the rotation matrix of the rotation vector phi (rad)."""
    a = float(np.linalg.norm(phi))
    K = skew(phi)
    if a < 1e-9:
        return np.eye(3) + K
    return np.eye(3) + np.sin(a) / a * K + (1.0 - np.cos(a)) / (a * a) * K @ K


def quaternion_from_rotation(R) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of the rotation matrix R (Drake's)."""
    return RotationMatrix(R).ToQuaternion().wxyz()
