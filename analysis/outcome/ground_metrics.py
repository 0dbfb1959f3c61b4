"""A walk's figures relative to the ground it crossed (a scenario's ground map; the truth, read
afterwards, never by the controllers): the trunk's height above the ground and its tilt from the
ground's own attitude, and the figures per soil patch. Pure functions of the logs and the map.

The ground under the trunk is the plane through the (true) map under the feet's nominal points
(the hips' projections, in the heading frame: terrain_view.support_plane), so that a step's edge,
a one-cell ramp of the map, does not read as a tilt of the ground.
"""

import math

import numpy as np

from locosoil.models.robots.robot import LEG_NAMES
from locosoil.systems.sensing.terrain_view import support_plane
from locosoil.analysis.outcome.walking_metrics import foot_slip_per_stance
from locosoil.systems.soil.contact_state import foot_position, penetration


def ground_under_trunk(height_map, state: np.ndarray, hips) -> tuple:
    """(z (N, m), normal (3 x N)): the ground plane under the trunk per sample of the state log
    (q rows: 0-3 the trunk's quaternion, 4-6 its position); flat (0, e_z) without a map."""
    n = state.shape[1]
    if height_map is None:
        return np.zeros(n), np.tile([[0.0], [0.0], [1.0]], (1, n))
    w, x, y, z = state[0:4]
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    zs, normals = np.zeros(n), np.zeros((3, n))
    for k in range(n):
        z0, roll, pitch = support_plane(height_map, float(state[4, k]), float(state[5, k]), float(yaw[k]), hips)
        zs[k] = z0
        a, b = -math.tan(pitch), math.tan(roll)  # the plane's slopes along heading and left
        c, s = math.cos(yaw[k]), math.sin(yaw[k])
        nv = np.array([-(a * c - b * s), -(a * s + b * c), 1.0])
        normals[:, k] = nv / np.linalg.norm(nv)
    return zs, normals


def tilt_from_ground(quaternions: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Angle (rad) between the trunk's z axis and the ground's normal (3 x N), per sample."""
    w, x, y, z = quaternions
    z_axis = np.array([2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)])
    return np.arccos(np.clip(np.sum(np.asarray(normals) * z_axis, axis=0), -1.0, 1.0))


def patch_figures(times, state, contact, contact_state, patch_of, names, commanded_speed) -> list:
    """Per soil region crossed (`patch_of(x, y)`: 0 the scenario's terrain, k the k-th patch;
    `names[k]` its soil's name), in order of index: the distance the trunk walked on it (m), the
    mean speed there and its relative error against `commanded_speed` (m/s), and of the feet that
    stood on it, the largest slip in one stance (m) and the deepest sinkage (m)."""
    xy = state[4:6]
    where = np.asarray(patch_of(xy[0], xy[1]), int)
    step, dt = np.hypot(np.diff(xy[0]), np.diff(xy[1])), np.diff(times)
    feet_on = np.array([np.asarray(patch_of(*foot_position(contact_state, leg)[:2]), int) for leg in LEG_NAMES])
    out = []
    for k in sorted(set(where.tolist()) | set(feet_on.ravel().tolist())):
        on = where[1:] == k
        moved, took = float(step[on].sum()), float(dt[on].sum())
        here = feet_on == k
        depth = np.array([penetration(contact_state, leg) for leg in LEG_NAMES])
        speed = moved / took if took > 0 else float("nan")
        out.append({"region": k, "soil": names[k], "distance": moved, "mean_speed": speed,
                    "speed_error": (speed - commanded_speed) / commanded_speed if commanded_speed > 0 and took > 0
                    else float("nan"),
                    "slip_max": foot_slip_per_stance(times, np.where(here, contact, 0.0), contact_state),
                    "sinkage_max": float(depth[here & (depth > 0.0)].max()) if np.any(here & (depth > 0.0)) else 0.0})
    return out
