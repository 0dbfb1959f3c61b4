"""The trunk EKF's measurements of one stance foot (TrunkStateEstimator's): the rows of its point in
the trunk frame and of its zero velocity, and a sinking foot's reset along the ground's normal.

Error state (NE = 27): [dp, dv, dtheta (body frame: R = R_hat Exp(dtheta)), df_1..4, db_a, db_w];
p (m), v (m/s), f_i (m) in the world frame, R = R_WB, w (rad/s) the bias-corrected gyro rate
(trunk frame); s_i (m) and J_i q_dot (m/s) the foot's point and velocity from the encoders
(trunk frame)."""

import numpy as np

from locosoil.systems.multibody.leg_kinematics import skew

NE = 27  # error-state size


def foot_blocks(p, v, R, w, s, Jqd, f, i) -> tuple:
    """((H, r) of foot i's position in the trunk frame, (H, r) of its zero velocity, world):
    s_i = R^T (f_i - p) and v + R (w x s_i + J_i q_dot) = 0, linearized at the estimate."""
    hi, u = R.T @ (f[i] - p), np.cross(w, s[i]) + Jqd[i]
    Hk, Hv = np.zeros((3, NE)), np.zeros((3, NE))
    Hk[:, 0:3] = -R.T
    Hk[:, 6:9] = skew(hi)
    Hk[:, 9 + 3 * i:12 + 3 * i] = R.T
    Hv[:, 3:6] = np.eye(3)
    Hv[:, 6:9] = -R @ skew(u)
    Hv[:, 24:27] = R @ skew(s[i])
    return (Hk, s[i] - hi), (Hv, -(v + R @ u))


def reset_along_normal(f, P, i, n, pf, sigma: float) -> None:
    """A sinking foot i, in place: its point's coordinate along the ground's unit normal n moved to
    the kinematics' point pf (m, world), its covariance there uncorrelated, sigma (m): a still point
    in the tangent plane only."""
    c = slice(9 + 3 * i, 12 + 3 * i)
    f[i] = f[i] + n * (n @ (pf - f[i]))
    A = np.eye(3) - np.outer(n, n)
    P[c, :] = A @ P[c, :]
    P[:, c] = P[:, c] @ A.T
    P[c, c] += np.outer(n, n) * sigma ** 2
