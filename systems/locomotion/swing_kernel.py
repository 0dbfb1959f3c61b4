"""The swing legs' arithmetic, compiled (numba, the `fast` extra; plain Python without it, the same
results): the swing-foot trajectories (gait_schedule's SwingTrajectory and StepOverTrajectory are
these), Raibert's foothold, and SwingLegController's two passes over the feet:
- `plan_feet`: the feet's kinematics; a stance foot's bounce check (reach down); a swing foot's
  lift-off bookkeeping and Raibert foothold;
- (SwingLegController, on a map with step edges: the footholds moved off the edges, in Python)
- `track_feet`: each swinging foot's path to its foothold, the operational-space PD that tracks
  it, the touchdown check, and J^T F into the leg torques.
Per foot, `feet` holds the controller's state (swing_leg_controller.PER_FOOT): [swinging,
t_liftoff, p_liftoff (3), touched in this window, stepping over an edge, the foothold's side].

`prm` (PARAMS' order): the SwingParams gains and heights, the gait's stance time, touchdown
depth, swing height and largest step. The ground is the height map as the kernels read it
(systems/soil/ground_frames.ground_point: `grid`, `meta`; NoMap: flat at z = 0).
"""

import math

import numpy as np

from locosoil.systems.multibody.serial_leg import FlushStaleCallers, serial_foot_kinematics, serial_leg_jacobians_world
from locosoil.systems.soil import ground_frames
from locosoil.systems.soil.ground_frames import ground_point

try:  # numba is the `fast` extra; without it the kernels are plain Python (slow, same results)
    from numba import njit
except ImportError:  # pragma: no cover - exercised where numba is absent
    def njit(*args, **kwargs):
        return (lambda f: f) if not args or not callable(args[0]) else args[0]

PARAMS = ("kp", "kd", "foot_mass", "reach_speed", "touchdown_force", "touchdown_speed", "touchdown_height",
          "liftoff_height", "arrive_fraction", "below_ground", "trunk_height", "stance_time", "depth",
          "swing_height", "max_step")
STEP_OVER = (0.35, 0.2, 0.8, 0.65)  # fractions of the swing: lift ends, travel starts, travel ends, descent starts
GRAVITY = 9.81  # m/s^2, the capture point's


@njit(cache=True)
def swing_windows(t, start, stop, period, duty, offsets, windows):
    """GaitSchedule.swing_window of each leg (offsets: the legs' phase offsets) into windows (n x 2):
    [t_liftoff, t_touchdown] of the swing a leg is in at t, or NaN (in stance); the same arithmetic,
    in the same order, so the same bits."""
    for i in range(offsets.shape[0]):
        windows[i, 0] = windows[i, 1] = np.nan
        if duty >= 1.0 or t < start:
            continue
        u = (t - start) / period + offsets[i]
        k = math.floor(u)
        if u - k < duty:
            continue
        t_lift = start + (k + duty - offsets[i]) * period
        if t_lift < start - 1e-12 or t_lift >= stop:
            continue
        windows[i, 0], windows[i, 1] = t_lift, start + (k + 1 - offsets[i]) * period


@njit(cache=True)
def minimum_jerk(s):
    """(r, r_dot, r_ddot) of the minimum-jerk blend 10 s^3 - 15 s^4 + 6 s^5 per unit s."""
    s = min(max(s, 0.0), 1.0)
    return s**3 * (10 - 15 * s + 6 * s * s), 30 * s * s * (1 - s) ** 2, 60 * s * (1 - s) * (1 - 2 * s)


@njit(cache=True)
def blend_coordinate(a0, a1, s, s0, s1, T):
    """(p, v, a) of one coordinate: the minimum-jerk blend from a0 to a1 over the fraction [s0, s1]
    of a motion of T s, at the fraction s (held at the ends outside it)."""
    w = s1 - s0
    r, rd, rdd = minimum_jerk((s - s0) / w)
    dp = a1 - a0
    return a0 + dp * r, dp * rd / (w * T), dp * rdd / (w * w * T * T)


@njit(cache=True)
def swing_point(p0, p1, t0, t1, height, t, out):
    """out (3 x 3) = [p; v; a] at t of the swing from p0 (m, world) at t0 to p1 at t1: a minimum-jerk
    path plus a bump of `height`, 64 s^3 (1 - s)^3 (1 at s = 1/2, zero value, slope and curvature
    at both ends)."""
    T = t1 - t0
    s = min(max((t - t0) / T, 0.0), 1.0)
    for k in range(3):
        out[0, k], out[1, k], out[2, k] = blend_coordinate(p0[k], p1[k], s, 0.0, 1.0, T)
    b = 64.0 * s**3 * (1 - s) ** 3
    bd = 64.0 * 3 * s * s * (1 - s) ** 2 * (1 - 2 * s)
    bdd = 64.0 * 6 * s * (1 - s) * (1 - 5 * s + 5 * s * s)
    out[0, 2] += height * b
    out[1, 2] += height * bd / T
    out[2, 2] += height * bdd / (T * T)


@njit(cache=True)
def step_over_point(p0, p1, t0, t1, apex, t, out):
    """out (3 x 3) = [p; v; a] at t of a swing over an edge: up to `apex` (m, world z) over the
    first 35 % of the swing, across from 20 % to 80 %, down to p1 over the last 35 % (STEP_OVER),
    each stretch a minimum-jerk blend."""
    T = t1 - t0
    s = min(max((t - t0) / T, 0.0), 1.0)
    lift, go, stop, down = STEP_OVER
    for k in range(3):
        out[0, k], out[1, k], out[2, k] = blend_coordinate(p0[k], p1[k], s, go, stop, T)
    if s <= down:
        out[0, 2], out[1, 2], out[2, 2] = blend_coordinate(p0[2], apex, s, 0.0, lift, T)
    else:
        out[0, 2], out[1, 2], out[2, 2] = blend_coordinate(apex, p1[2], s, down, 1.0, T)


@njit(cache=True)
def raibert_xy(hx, hy, vx, vy, cx, cy, stance_duration, trunk_height, max_step, gravity):
    """The touchdown point (x, y): the hip at touchdown (hx, hy) plus half a stance of the commanded
    velocity (cx, cy) and the capture-point feedback sqrt(h / g) (v - v_cmd), the step clipped to
    `max_step` (m)."""
    half, k = 0.5 * stance_duration, math.sqrt(trunk_height / gravity)
    sx = half * cx + k * (vx - cx)
    sy = half * cy + k * (vy - cy)
    n = math.sqrt(sx * sx + sy * sy)
    if n > max_step:
        sx, sy = sx * (max_step / n), sy * (max_step / n)
    return hx + sx, hy + sy


@njit(cache=True)
def path_peak_grid(grid, meta, x0, y0, x1, y1, samples):
    """The highest ground (m) along the horizontal segment (x0, y0) -> (x1, y1), ends included."""
    dx, dy = x1 - x0, y1 - y0
    top = -np.inf
    for k in range(samples):
        top = max(top, ground_point(grid, meta, x0 + k / (samples - 1) * dx, y0 + k / (samples - 1) * dy)[0])
    return top


@njit(cache=True)
def _add_jt_f(J, F0, F1, F2, tau, i):
    for c in range(3):
        tau[3 * i + c] += J[0, c] * F0 + J[1, c] * F1 + J[2, c] * F2


@njit(cache=True)
def plan_feet(x, nq, chain, qi, vi, R_WB, t, windows, v_cmd, pressing, feet, tau, contact, prm, p_BH, grid, meta,
              fk, Jw, xy, swinging):
    """The first pass (see the module docstring), in place: fk (4 x 9: serial_foot_kinematics'),
    Jw (4 x 3 x 3: the legs' world Jacobians), `feet`, the stance feet's reach-down into tau and
    contact (0: not in stance), swinging (1: tracked as a swing foot this update) and its
    foothold xy (4 x 2). windows: per foot [t_liftoff, t_touchdown] of its swing, nan in stance;
    v_cmd (4 x 2, m/s, world): the command at each swinging foot's touchdown time."""
    kp, kd, liftoff_height, below = prm[0], prm[1], prm[7], prm[9]
    serial_foot_kinematics(x, nq, chain, qi, vi, fk)
    serial_leg_jacobians_world(x, chain, qi, R_WB, Jw)
    vx, vy = x[nq + 3], x[nq + 4]
    for i in range(fk.shape[0]):
        s = feet[8 * i:8 * (i + 1)]
        contact[i], swinging[i] = 1.0, 0.0
        px, py, pz = fk[i, 3], fk[i, 4], fk[i, 5]
        ground = ground_point(grid, meta, px, py)[0] - prm[12]  # m, where this foot expects the ground
        t0, t1 = windows[i, 0], windows[i, 1]
        in_swing = not math.isnan(t0)
        if not in_swing:
            s[0], s[5] = 0.0, 0.0  # stance (a new window starts untouched)
        if not in_swing or (s[5] == 1.0 and abs(s[1] - t0) < 1e-9):  # stance
            if pz > ground + liftoff_height and pressing[i] == 0.0:  # bounced off (or not down): reach down
                _add_jt_f(Jw[i], -kd * fk[i, 6], -kd * fk[i, 7], kp * (ground - below - pz) - kd * fk[i, 8], tau, i)
                contact[i] = 0.0
            continue
        if s[0] == 0.0 or abs(s[1] - t0) > 1e-9:  # lift-off (a new window)
            s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7] = 1.0, t0, px, py, pz, 0.0, 0.0, 0.0
        # The foothold: under the hip at touchdown, Raibert with capture-point feedback.
        hx = x[4] + p_BH[i, 0] * R_WB[0, 0] + p_BH[i, 1] * R_WB[0, 1] + p_BH[i, 2] * R_WB[0, 2]
        hy = x[5] + p_BH[i, 0] * R_WB[1, 0] + p_BH[i, 1] * R_WB[1, 1] + p_BH[i, 2] * R_WB[1, 2]
        ahead = max(t1 - t, 0.0)
        xy[i, 0], xy[i, 1] = raibert_xy(hx + v_cmd[i, 0] * ahead, hy + v_cmd[i, 1] * ahead, vx, vy, v_cmd[i, 0],
                                        v_cmd[i, 1], prm[11], prm[10], prm[14], GRAVITY)
        swinging[i] = 1.0


@njit(cache=True)
def track_feet(t, windows, feet, tau, contact, prm, grid, meta, fk, Jw, xy, swinging, path):
    """The second pass (see the module docstring), in place on feet, tau and contact; path (3 x 3):
    scratch."""
    kp, kd, mass, reach = prm[0], prm[1], prm[2], prm[3]
    below, depth, swing_height = prm[9], prm[12], prm[13]
    mapped = meta[0] != 0.0
    for i in range(fk.shape[0]):
        if swinging[i] == 0.0:
            continue
        s = feet[8 * i:8 * (i + 1)]
        t0, t1 = windows[i, 0], windows[i, 1]
        z1 = ground_point(grid, meta, xy[i, 0], xy[i, 1])[0]
        p1 = np.array([xy[i, 0], xy[i, 1], z1 - depth - below])
        t_arrive = t0 + prm[8] * (t1 - t0)
        apex = swing_height  # over the higher end, and over the ground between them
        peak = path_peak_grid(grid, meta, s[2], s[3], xy[i, 0], xy[i, 1], 12) if mapped else 0.0
        if mapped:
            apex += max(0.0, peak - max(s[4], z1))
        if s[6] == 1.0:
            step_over_point(s[2:5], p1, t0, t_arrive, max(s[4], z1, peak) + swing_height, t, path)
        else:
            swing_point(s[2:5], p1, t0, t_arrive, apex, t, path)
        vdx, vdy, vdz = path[1, 0], path[1, 1], path[1, 2]
        pdz = path[0, 2]
        if t > t_arrive:  # late: keep reaching down
            pdz = pdz - reach * (t - t_arrive)
            vdx, vdy, vdz = 0.0, 0.0, -reach
        F0 = mass * path[2, 0] + kp * (path[0, 0] - fk[i, 3]) + kd * (vdx - fk[i, 6])
        F1 = mass * path[2, 1] + kp * (path[0, 1] - fk[i, 4]) + kd * (vdy - fk[i, 7])
        F2 = mass * path[2, 2] + kp * (pdz - fk[i, 5]) + kd * (vdz - fk[i, 8])
        phase = (t - t0) / (t1 - t0)
        if (phase > 0.5 and fk[i, 5] < p1[2] + below + prm[6] and F2 < -prm[4] and fk[i, 8] > -prm[5]):
            s[0], s[5] = 0.0, 1.0  # touched down: stance from now on in this window
            continue
        _add_jt_f(Jw[i], F0, F1, F2, tau, i)
        contact[i] = 0.0


# their caches hold the compiled functions they call from these files (and serial_leg's)
FlushStaleCallers(path_peak_grid, plan_feet, track_feet, sources=[ground_frames.__file__])
