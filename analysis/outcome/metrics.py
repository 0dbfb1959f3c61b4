"""Pure functions of logs: trunk tilt and height, sinkage, slip, steady-state error, settle time.

Logs are numpy arrays as Drake's VectorLog gives them: `data` with one column per sample,
`times` (s). State layout is the plant's: q = [qw qx qy qz x y z, joints], v = [w, v, joints].
contact_state rows are SoilContactForce's, read by leg and field name through
`locosoil.systems.soil.contact_state`.
"""

from __future__ import annotations

import numpy as np

from locosoil.systems.soil.contact_state import contact_field, foot_position


def trunk_tilt(quaternions: np.ndarray) -> np.ndarray:
    """Angle (rad) between the trunk's z axis and the world's z, per sample.

    Args:
        quaternions: 4 x N (qw, qx, qy, qz), unit.
    """
    qx, qy = quaternions[1], quaternions[2]
    cos_tilt = np.clip(1.0 - 2.0 * (qx * qx + qy * qy), -1.0, 1.0)
    return np.arccos(cos_tilt)


def window_mean(times: np.ndarray, values: np.ndarray, window: float) -> np.ndarray:
    """Mean of `values` (... x N) over the samples with t >= t_end - window (s)."""
    mask = times >= times[-1] - window - 1e-12
    return values[..., mask].mean(axis=-1)


def foot_slip(contact_state: np.ndarray, leg: str) -> np.ndarray:
    """Horizontal displacement (m) of a foot (by leg name) from its position at the first sample."""
    p = foot_position(contact_state, leg)
    return np.hypot(p[0] - p[0, 0], p[1] - p[1, 0])


def max_over_legs(contact_state: np.ndarray, field: str) -> float:
    """The largest value of one contact-state field (e.g. "d") over every foot and sample."""
    from locosoil.models.robots.robot import LEG_NAMES

    return max(float(np.max(contact_field(contact_state, leg, field))) for leg in LEG_NAMES)


def steady_state_error(times, positions, target, window: float = 0.5) -> np.ndarray:
    """Absolute per-axis error (m) of the mean position over the last `window` s vs `target`."""
    return np.abs(window_mean(times, positions, window) - np.asarray(target, dtype=float))


def settle_time(times, positions, target, tolerance: float = 5e-3) -> float:
    """First time (s) after which the error norm stays under `tolerance` (m); inf if never."""
    err = np.linalg.norm(positions - np.asarray(target, dtype=float)[:, None], axis=0)
    outside = np.nonzero(err >= tolerance)[0]
    if len(outside) == 0:
        return float(times[0])
    if outside[-1] == len(times) - 1:
        return float("inf")
    return float(times[outside[-1] + 1])


def percentile(values, q: float) -> float:
    """q-th percentile of a sequence, NaN when empty."""
    values = np.asarray(values, dtype=float)
    return float(np.percentile(values, q)) if values.size else float("nan")


def solve_time_figures(status_times, status, period: float) -> tuple:
    """From an MPC's logged `status` ([solver status, solve ms, linearizations] per controller
    tick, sampled at `status_times`): ({p50, p99, max} of the solve times (ms), the deadline
    misses: ticks whose solve took longer than the tick `period` (s)). The sample at t = 0 is the
    status before the first tick and is left out."""
    ms = np.asarray(status)[1][np.asarray(status_times) > 0]
    figures = {"p50": percentile(ms, 50), "p99": percentile(ms, 99), "max": float(ms.max()) if ms.size else float("nan")}
    return figures, int(np.sum(ms > 1e3 * period))


def end_effector_positions(plant, states: np.ndarray) -> np.ndarray:
    """p_WE (3 x N, m) of logged plant states (nq + nv rows, N columns)."""
    from locosoil.models.robots.robot import END_EFFECTOR

    ctx = plant.CreateDefaultContext()
    frame = plant.GetFrameByName(END_EFFECTOR)
    nq = plant.num_positions()
    out = np.zeros((3, states.shape[1]))
    for k in range(states.shape[1]):
        plant.SetPositions(ctx, states[:nq, k])
        out[:, k] = frame.CalcPoseInWorld(ctx).translation()
    return out


def end_effector_rotation_errors(plant, states: np.ndarray, R_WT) -> np.ndarray:
    """The angle (N, rad) between the end-effector frame's orientation R_WE and R_WT (3 x 3) at
    each logged plant state (nq + nv rows, N columns)."""
    from pydrake.math import RotationMatrix

    from locosoil.models.robots.robot import END_EFFECTOR

    ctx = plant.CreateDefaultContext()
    frame = plant.GetFrameByName(END_EFFECTOR)
    nq = plant.num_positions()
    R_TW = RotationMatrix(np.asarray(R_WT, float)).inverse()
    out = np.zeros(states.shape[1])
    for k in range(states.shape[1]):
        plant.SetPositions(ctx, states[:nq, k])
        out[k] = (R_TW @ frame.CalcPoseInWorld(ctx).rotation()).ToAngleAxis().angle()
    return out


def quaternion_to_rotation(q: np.ndarray) -> np.ndarray:
    """R_WB (N x 3 x 3) of unit quaternions q (4 x N, qw qx qy qz)."""
    w, x, y, z = q
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def in_trunk_frame(states: np.ndarray, p_W: np.ndarray) -> np.ndarray:
    """p_BP (3 x N, m): world points p_W (3 x N, or 3 for a fixed point) expressed in the trunk
    frame B of each logged state (X_WB from q[0:7])."""
    R_WB = quaternion_to_rotation(states[0:4])
    p_WB = states[4:7]
    p_W = np.asarray(p_W, float)
    if p_W.ndim == 1:
        p_W = np.repeat(p_W[:, None], states.shape[1], axis=1)
    return np.einsum("nji,jn->in", R_WB, p_W - p_WB)
