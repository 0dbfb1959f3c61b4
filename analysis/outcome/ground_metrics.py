"""A walk's figures relative to the ground it crossed (a scenario's ground map; the truth, read
afterwards, never by the controllers): the trunk's height above the ground and its tilt from the
ground's own attitude, and the figures per soil patch. Pure functions of the logs and the map;
and the footprints a Bekker soil left, read from a run's Context.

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
    `names[k]` its soil's name), in order of index: the distance the trunk walked on it (m); over
    the samples on it where the command was at its plateau (`commanded_speed`, m/s per sample, at
    its largest), the mean speed and its relative error against the command's; and of the feet
    that stood on it, the largest slip in one stance (m) and the deepest sinkage (m)."""
    xy = state[4:6]
    where = np.asarray(patch_of(xy[0], xy[1]), int)
    step, dt = np.hypot(np.diff(xy[0]), np.diff(xy[1])), np.diff(times)
    feet_on = np.array([np.asarray(patch_of(*foot_position(contact_state, leg)[:2]), int) for leg in LEG_NAMES])
    out = []
    asked = np.asarray(commanded_speed, float)[1:]
    plateau = (asked > 0.0) & (asked >= asked.max() - 1e-9)
    depth = np.array([penetration(contact_state, leg) for leg in LEG_NAMES])
    for k in sorted(set(where.tolist()) | set(feet_on.ravel().tolist())):
        on = where[1:] == k
        cruise = on & plateau
        took = float(dt[cruise].sum())
        speed = float(step[cruise].sum()) / took if took > 0 else float("nan")
        want = float(np.mean(asked[cruise])) if took > 0 else float("nan")
        here = feet_on == k
        out.append({"region": k, "soil": names[k], "distance": float(step[on].sum()), "mean_speed": speed,
                    "speed_error": (speed - want) / want if took > 0 else float("nan"),
                    "slip_max": foot_slip_per_stance(times, np.where(here, contact, 0.0), contact_state),
                    "sinkage_max": float(depth[here & (depth > 0.0)].max()) if np.any(here & (depth > 0.0)) else 0.0})
    return out


EDGE_SLOPE = 1.0  # |grad z| beyond which the map is a step's edge (45 deg; a slope of 10 deg is 0.18)
EDGE_REACH = 0.02  # m: a foot this close to an edge's cell is at the edge


def edge_strikes(times, contact, contact_state, height_map) -> int:
    """Swing feet that struck a step's edge: entries of a foot into the soil while it swings (its
    stance flag 0) within EDGE_REACH of the map's edge cells (|grad z| > EDGE_SLOPE); 0 without a map."""
    if height_map is None:
        return 0
    strikes = 0
    offsets = [(0.0, 0.0), (EDGE_REACH, 0.0), (-EDGE_REACH, 0.0), (0.0, EDGE_REACH), (0.0, -EDGE_REACH)]
    for i, leg in enumerate(LEG_NAMES):
        p, d = foot_position(contact_state, leg), penetration(contact_state, leg)
        hit = (contact[i] < 0.5) & (d > 0.0)
        entries = np.where(hit & ~np.r_[False, hit[:-1]])[0]
        for k in entries:
            steep = max(float(np.hypot(*height_map.gradient(p[0, k] + dx, p[1, k] + dy))) for dx, dy in offsets)
            strikes += steep > EDGE_SLOPE
    return int(strikes)


def foot_radius(info):
    """The Bekker pad's radius (m) of the scene's Bekker soil (the terrain's or a patch's), or None."""
    soils = [info.soil, *(info.ground.soils if info.ground is not None else ())]
    return next((s.foot_radius for s in soils if getattr(s, "foot_radius", None) is not None), None)


def footprints(diagram, root_context):
    """The footprints left so far (k x 5: x, y (m), plastic depth z_p (m), peak pressure (Pa), the
    time it was made (s)), or None on a soil that leaves none (the spring-damper is elastic)."""
    from locosoil.systems.soil.bekker_soil_force import footprint_rows

    station = diagram.GetSubsystemByName("station")
    if not station.HasOutputPort("footprints"):
        return None
    port = station.GetOutputPort("footprints")
    return footprint_rows(port.Eval(station.GetMyContextFromRoot(root_context)))
