"""What the walking controllers read of the ground: its shape, as a height map from perception
(`models.ground.height_map.HeightMap`: the true map under the ideal robot, the map with a seeded
error field under the realistic one), never its soil. None is flat ground at z = 0. Pure
functions of plain floats (called every controller tick).

- `height(view, x, y)`: the ground's z (m) under (x, y);
- `support_plane(view, x, y, yaw, points)`: the plane through the ground under the feet's nominal
  points (`points`: x, y in the heading frame, about (x, y)), least squares: its height at (x, y),
  and its roll and pitch in the heading frame (rad; RollPitchYaw's: pitch > 0 is nose down, so
  an uphill slope ahead gives pitch < 0; roll > 0 lifts the left side);
- `path_peak(view, p0, p1, samples)`: the highest ground along the straight horizontal line from
  p0 to p1 (m), for a swing's clearance over a step.
"""

import math

import numpy as np

VIEW_ERROR_WAVELENGTH = 0.5  # m, the perceived map's error field: band-limited around this


def PerceivedMap(true_map, error: float, seed: int):
    """The height map a robot's perception gives: `true_map` (a HeightMap) plus a seeded,
    band-limited error field whose largest |z| over the map's nodes is `error` (m); the true map
    itself at error 0."""
    from locosoil.models.ground.height_map import HeightMap, RoughHeights

    if true_map is None or error <= 0.0:
        return true_map
    ny, nx = true_map.z.shape
    X, Y = np.meshgrid(true_map.origin[0] + true_map.resolution * np.arange(nx),
                       true_map.origin[1] + true_map.resolution * np.arange(ny))
    noise = RoughHeights(X, Y, error, VIEW_ERROR_WAVELENGTH, seed)
    return HeightMap(true_map.z + noise, true_map.origin, true_map.resolution)


def height(view, x: float, y: float) -> float:
    return 0.0 if view is None else float(view.height(float(x), float(y)))


def gradient(view, x: float, y: float) -> tuple:
    """(dz/dx, dz/dy) of the ground under (x, y); (0, 0) flat."""
    return (0.0, 0.0) if view is None else view.gradient(float(x), float(y))


def support_plane(view, x: float, y: float, yaw: float, points) -> tuple:
    """(z (m), roll, pitch (rad)) of the ground plane under the nominal feet (see the module docstring)."""
    if view is None:
        return 0.0, 0.0, 0.0
    c, s = math.cos(yaw), math.sin(yaw)
    P = np.asarray(points, float)
    z = np.array([view.height(float(x + c * u - s * w), float(y + s * u + c * w)) for u, w in P])
    A = np.column_stack([P[:, 0], P[:, 1], np.ones(len(P))])  # z = a u + b w + z0 in the heading frame
    a, b, z0 = np.linalg.lstsq(A, z, rcond=None)[0]
    # Heading-frame normal (-a, -b, 1): pitch about y turns x toward -z, roll about x turns y toward +z.
    return float(z0), float(math.atan(b)), float(-math.atan(a))


def path_peak(view, p0, p1, samples: int = 12) -> float:
    """The highest ground (m) along the horizontal segment p0 -> p1 (x, y), ends included."""
    if view is None:
        return 0.0
    x0, y0, dx, dy = float(p0[0]), float(p0[1]), float(p1[0] - p0[0]), float(p1[1] - p0[1])
    return max(view.height(x0 + k / (samples - 1) * dx, y0 + k / (samples - 1) * dy) for k in range(samples))


EDGE_SLOPE = 1.0  # |grad z| beyond which the map is a step's edge (45 deg)


def steepest(view, p0, p1, samples: int = 12) -> float:
    """The largest |grad z| of the map along the horizontal segment p0 -> p1; 0 without a map."""
    if view is None:
        return 0.0
    worst = 0.0
    for k in range(samples):
        f = k / (samples - 1)
        gx, gy = view.gradient(float(p0[0] + f * (p1[0] - p0[0])), float(p0[1] + f * (p1[1] - p0[1])))
        worst = max(worst, math.hypot(float(gx), float(gy)))
    return worst


def clear_foothold(view, xy, direction, margin: float = 0.06, search: float = 0.3, side: float = 0.0):
    """(xy', side'): `xy` moved along the unit horizontal `direction` by the least multiple of 1 cm
    up to `search` m that puts it `margin` m from every edge of the map (|grad z| > EDGE_SLOPE), as
    a perceptive foothold planner would. `side` 0: the nearer of back and forward (back first at a
    tie), side' the one taken; -1 or +1: that side only (the caller keeps the side for the rest of
    the swing, so the foothold does not jump across the edge as the capture point moves). `xy`
    itself (and `side`) when it is clear or no spot is found."""
    if view is None:
        return xy, side
    d = np.asarray(direction, float)[:2]
    across = np.array([-d[1], d[0]])

    def clear(p):
        return (steepest(view, p - margin * d, p + margin * d, 9) <= EDGE_SLOPE
                and steepest(view, p - margin * across, p + margin * across, 5) <= EDGE_SLOPE)

    xy = np.asarray(xy, float)
    if clear(xy):
        return xy, side
    signs = (-1.0, 1.0) if side == 0.0 else (side,)
    for k in range(1, int(round(search / 0.01)) + 1):
        for sign in signs:
            p = xy + sign * 0.01 * k * d
            if clear(p):
                return p, sign
    return xy, side
