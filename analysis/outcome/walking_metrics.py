"""Pure functions of a walk's logs: speed and heading, trunk height and tilt, foot slip per
stance, touchdown timing against the schedule.

Logs as Drake's VectorLog gives them (rows are signals, columns samples): `times` (s), `state`
([q; v]), `contact` (4, the swing controller's stance flags), `contact_state` (32).
"""

import numpy as np

from locosoil.models.robots.robot import LEG_NAMES
from locosoil.systems.soil.contact_state import foot_position, penetration


def heading(state: np.ndarray) -> np.ndarray:
    """The trunk's yaw (rad) per sample, from q[0:4]."""
    w, x, y, z = state[0], state[1], state[2], state[3]
    return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def estimator_drift(x: np.ndarray, xe: np.ndarray) -> dict:
    """The estimated trunk against the truth over a log (state rows, samples aligned): the path's
    length (m), the horizontal position error at the end and at its largest (m), the height error
    at the end (m), the yaw error at the end (deg), and per distance (%, deg/m; None under 0.5 m)."""
    n = min(x.shape[1], xe.shape[1])
    x, xe = x[:, :n], xe[:, :n]
    dist = float(np.sum(np.hypot(np.diff(x[4]), np.diff(x[5]))))
    err = np.hypot(xe[4] - x[4], xe[5] - x[5])
    dyaw = np.degrees(np.angle(np.exp(1j * (heading(xe) - heading(x)))))
    return {"distance": dist, "position_drift": float(err[-1]), "position_drift_max": float(err.max()),
            "height_drift": float(xe[6, -1] - x[6, -1]), "yaw_drift_deg": float(dyaw[-1]),
            "drift_percent": float(100.0 * err[-1] / dist) if dist > 0.5 else None,
            "yaw_drift_deg_per_m": float(dyaw[-1] / dist) if dist > 0.5 else None}


def mean_path_speed(times, state, t0: float, t1: float, period: float) -> float:
    """The trunk's mean horizontal speed (m/s) along its path over [t0, t1]: the path averaged
    over each gait period (the steps' sway, a pace's side-to-side rocking, averaged out), its
    length over the time between the first and last period's centres (a turn's arc counts whole,
    which a straight-line fit would not)."""
    edges = np.arange(t0, t1 + 1e-9, period)
    if len(edges) < 3:
        return float("nan")
    centres = []
    for a, b in zip(edges[:-1], edges[1:]):
        m = (times >= a) & (times < b)
        centres.append(state[4:6, m].mean(axis=1))
    centres = np.array(centres).T
    return float(np.sum(np.linalg.norm(np.diff(centres, axis=1), axis=0)) / (edges[-2] - edges[0]))


def velocity_rms_error(times, state, nq: int, commanded, t0: float, t1: float) -> float:
    """The rms (m/s) over [t0, t1] of the trunk's horizontal velocity (world, from the state's
    v_WB_W: the plant's floating-base velocity [w; v] follows the nq positions) against the
    commanded one, `commanded(t, yaw)` -> v_W (2,), the command turned by the trunk's own
    heading. Each sample counts, the steps' sway included: it measures the achieved velocity,
    not the integrated reference the MPC tracks."""
    m = (times >= t0) & (times <= t1)
    if not np.any(m):
        return float("nan")
    yaw = heading(state[:, m])
    v_cmd = np.array([commanded(t, y) for t, y in zip(times[m], yaw)]).T
    err = state[nq + 3:nq + 5, m] - v_cmd
    return float(np.sqrt(np.mean(np.sum(err ** 2, axis=0))))


def commanded_distance(times, speed_of) -> float:
    """The distance (m) the command asks for over `times`: the trapezoid integral of its speed
    `speed_of(t)` (m/s)."""
    s = np.array([speed_of(t) for t in times])
    return float(np.sum(0.5 * (s[1:] + s[:-1]) * np.diff(times)))


def foot_slip_per_stance(times, contact, contact_state) -> float:
    """The largest horizontal travel (m) of a foot within one stance interval (flag 1 and in the
    soil), over all feet and stances."""
    worst = 0.0
    for i, leg in enumerate(LEG_NAMES):
        down = (contact[i] > 0.5) & (penetration(contact_state, leg) > 0.0)
        p = foot_position(contact_state, leg)[:2]
        start = None
        for k in range(len(times) + 1):
            if k < len(times) and down[k]:
                start = k if start is None else start
            elif start is not None:
                seg = p[:, start:k]
                worst = max(worst, float(np.max(np.linalg.norm(seg - seg[:, :1], axis=0))))
                start = None
    return worst


def touchdown_errors(times, contact, schedule) -> np.ndarray:
    """Actual minus planned touchdown time (s) of every completed swing of every foot."""
    out = []
    for i, leg in enumerate(LEG_NAMES):
        rise = np.nonzero((contact[i, 1:] > 0.5) & (contact[i, :-1] < 0.5))[0] + 1
        for k in rise:
            window = schedule.swing_window(leg, times[k] - 1e-9) or schedule.swing_window(leg, times[k - 1])
            if window is not None:
                out.append(times[k] - window[1])
    return np.array(out)


def end_effector_deviation_series(plant, state, frame: str = "world", R_ref=None):
    """(distance (m), rotation (deg)) per sample of the end effector from where it was at the
    first sample (the point it is held at), measured in world or in the trunk frame; the rotation
    from R_ref (3 x 3, in that frame: the orientation it is held at) when given."""
    from locosoil.models.robots.robot import END_EFFECTOR, floating_body

    ctx = plant.CreateDefaultContext()
    ee = plant.GetFrameByName(END_EFFECTOR)
    ref = plant.world_frame() if frame == "world" else floating_body(plant).body_frame()
    nq = plant.num_positions()
    p, R = [], []
    for k in range(state.shape[1]):
        plant.SetPositions(ctx, state[:nq, k])
        X = ee.CalcPose(ctx, ref)
        p.append(X.translation())
        R.append(X.rotation())
    d = np.linalg.norm(np.array(p) - p[0], axis=1)
    if R_ref is not None:
        from pydrake.math import RotationMatrix

        R = [RotationMatrix(np.asarray(R_ref, float))] + R  # the held orientation first, dropped below
        return d, np.array([np.degrees((R[0].inverse() @ r).ToAngleAxis().angle()) for r in R[1:]])
    return d, np.array([np.degrees((R[0].inverse() @ r).ToAngleAxis().angle()) for r in R])


def end_effector_deviation(plant, state, frame: str = "world", mask=None, R_ref=None):
    """(max, rms) of end_effector_deviation_series's distance (m) over the samples in `mask`
    (default all), and its largest rotation (deg; from R_ref when given)."""
    d, angles = end_effector_deviation_series(plant, state, frame, R_ref)
    mask = np.ones(len(d), bool) if mask is None else np.asarray(mask, bool)
    d, angles = d[mask], angles[mask]
    if len(d) == 0:  # no sample in the mask (a run that ended before it)
        return float("nan"), float("nan"), float("nan")
    return float(d.max()), float(np.sqrt(np.mean(d * d))), float(angles.max())
