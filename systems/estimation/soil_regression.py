"""The soil estimator's normal-law regression, as pure functions of arrays (state in, state out).

Per foot, a bank of recursive least squares (RLS) with forgetting, one per candidate law: eq. 3
(linear, n = 1, damper B d_dot) and eq. 4 on a grid of exponents (damper lambda d^n d_dot). Each
fits the two coefficients of
    f_n = K d^n + b g(d) d_dot+,    g = 1 (eq. 3) or d^n (eq. 4),  d_dot+ = max(d_dot, 0)
(the damper acts only while the foot penetrates, as the law says), in scaled units (d in mm,
d_dot in mm/s) so that the information matrix stays well conditioned. The candidates' a-priori
(predictive) squared residuals, forgotten more slowly (whole loading cycles), choose the law:
the best candidate, and for eq. 4 a parabola through the residuals of its neighbours gives n,
with ln K and ln lambda interpolated at that n (a narrow band of depths makes ln K_c linear in
n_c). Variances: sigma^2 P per
coefficient (sigma^2 the best candidate's mean residual, P the inverse information); for n, from
the parabola's curvature, sd_n = sqrt(J_min / (N_eff a)). The forgetting is directional (see
`update_normal`): no wind-up in a direction the data stop exciting. A change of soil under a foot
(its best law's prediction off by 50 % for 20 ms) resets that foot's banks (`reset_changed`).
"""

import dataclasses

import numpy as np

N_GRID = np.round(np.arange(0.5, 2.5001, 0.05), 10)
CANDIDATE_N = np.concatenate([[1.0], N_GRID])  # candidate 0: eq. 3; then eq. 4 on the grid
CANDIDATE_NONLINEAR = np.concatenate([[False], np.ones(len(N_GRID), bool)])
N_CANDIDATES = len(CANDIDATE_N)
D_SCALE = 1e3  # regressors in mm and mm/s


@dataclasses.dataclass(frozen=True)
class RegressionParams:
    forgetting: float = 0.995  # per sample (2 kHz: a memory of ~0.1 s of stance, half a trot's)
    # per sample, the candidates' residuals (the law's choice, n): a memory of ~0.5 s of stance,
    # so that the choice sees whole loading cycles, not only the last mid-stance
    selection_forgetting: float = 0.999
    p0: float = 1e8  # initial covariance (scaled units): the prior's information is 1 / p0
    min_force: float = 5.0  # N, least normal force of a sample
    huber: float = 3.0  # residual scales beyond which a sample's weight falls (Huber)
    # A change of soil: the best candidate's a-priori error beyond this share of the force for
    # `reset_samples` samples in a row resets that foot's banks to the prior (the old soil's
    # information, larger where its sinkage was deeper, would otherwise outweigh the new soil's
    # for thousands of samples: measured, loose clay to gravel never re-converged).
    reset_error: float = 0.5
    reset_samples: int = 40
    min_samples: float = 40.0  # effective samples before the normal law is valid
    max_sd_K: float = 0.2  # relative sd of K below which the normal law is valid
    # the best law's rms a-priori residual over the rms force below which it is valid: a law that
    # does not explain the force (a sinkage the robot cannot resolve: under `realistic`, the EKF's
    # millimetres against sand's 20 um) is no estimate, however many samples it has
    max_residual: float = 0.1


def initial_normal(n_feet: int, p0: float):
    """(theta (F, C, 2), R (F, C, 2, 2), z (F, C, 2), J (F, C), N (F)): the banks before any data
    (coefficients, information matrix and vector, residuals, effective samples)."""
    theta = np.zeros((n_feet, N_CANDIDATES, 2))
    R = np.broadcast_to(np.eye(2) / p0, (n_feet, N_CANDIDATES, 2, 2)).copy()
    return theta, R, np.zeros_like(theta), np.zeros((n_feet, N_CANDIDATES)), np.zeros(n_feet)


def regressors(d, d_dot):
    """phi (F, C, 2) of depths d (F, m) and rates d_dot (F, m/s) for every candidate."""
    ds = np.maximum(np.asarray(d, float), 0.0)[:, None] * D_SCALE
    dn = ds ** CANDIDATE_N[None, :]
    vs = np.maximum(np.asarray(d_dot, float), 0.0)[:, None] * D_SCALE
    g = np.where(CANDIDATE_NONLINEAR[None, :], dn, 1.0)
    return np.stack([dn, g * vs], axis=-1)


def reset_changed(theta, R, z, J, N, misses, active, d, d_dot, f_n, params: RegressionParams):
    """The change detector: per active foot, whether the best candidate's a-priori error exceeds
    `reset_error` of the force; `misses` counts such samples in a row (F); a foot at
    `reset_samples` has its banks reset to the prior. Returns (theta, R, z, J, N, misses)."""
    theta, R, z, J, N, misses = theta.copy(), R.copy(), z.copy(), J.copy(), N.copy(), np.array(misses, float)
    fresh = initial_normal(1, params.p0)
    for f in np.flatnonzero(active):
        if N[f] <= params.min_samples:
            continue
        c = int(np.argmin(J[f] / N[f]))
        phi = regressors(np.array([d[f]]), np.array([d_dot[f]]))[0, c]
        e = float(f_n[f] - phi @ theta[f, c])
        misses[f] = misses[f] + 1.0 if abs(e) > params.reset_error * abs(f_n[f]) else 0.0
        if misses[f] >= params.reset_samples:
            theta[f], R[f], z[f], J[f], N[f], misses[f] = fresh[0][0], fresh[1][0], fresh[2][0], fresh[3][0], 0.0, 0.0
    return theta, R, z, J, N, misses


def update_normal(theta, R, z, J, N, active, d, d_dot, f_n, params: RegressionParams):
    """One least-squares step of every candidate on the feet flagged `active` (F bools) with their
    sample (d, d_dot, f_n); returns the new (theta, R, z, J, N) (the inputs are not changed).

    Directional forgetting, in information form: before a sample with regressor phi the
    information along phi is scaled by `forgetting` (R -= (1 - lambda) R phi phi^T R / phi^T R phi,
    z likewise, so theta is unchanged), then the sample is added (R += w phi phi^T, z += w phi f,
w Huber's weight of its a-priori residual).
    Information in a direction the data stop exciting (the damper, while the foot stands still)
    is kept until new data excite it; what they do excite follows a new soil within ~1 / (1 -
    lambda) samples."""
    theta, R, z, J, N = theta.copy(), R.copy(), z.copy(), J.copy(), N.copy()
    if not np.any(active):
        return theta, R, z, J, N
    lam = params.forgetting
    phi = regressors(np.asarray(d)[active], np.asarray(d_dot)[active])  # (A, C, 2)
    th, Ra, za = theta[active], R[active], z[active]
    y = np.asarray(f_n, float)[active][:, None]
    e = y - np.einsum("acj,acj->ac", phi, th)  # a-priori residual
    Rphi = np.einsum("acij,acj->aci", Ra, phi)
    q = np.maximum(np.einsum("aci,aci->ac", phi, Rphi), 1e-300)
    Ra = Ra - (1.0 - lam) * Rphi[..., :, None] * Rphi[..., None, :] / q[..., None, None]
    za = za - (1.0 - lam) * Rphi * (np.einsum("aci,aci->ac", Rphi, th) / q)[..., None]
    # Huber's weight: a sample beyond `huber` residual scales (a hard impact, where the soil's
    # implicit step is furthest from its law) is taken at that many scales.
    Na = N[active][:, None]
    scale = np.sqrt(J[active] / np.maximum(Na, 1e-12))
    limit = params.huber * scale
    w = np.where((Na > params.min_samples) & (np.abs(e) > limit), limit / np.maximum(np.abs(e), 1e-300), 1.0)
    Ra = Ra + w[..., None, None] * phi[..., :, None] * phi[..., None, :]
    za = za + (w * y)[..., None] * phi
    det = Ra[..., 0, 0] * Ra[..., 1, 1] - Ra[..., 0, 1] * Ra[..., 1, 0]
    th = np.stack([Ra[..., 1, 1] * za[..., 0] - Ra[..., 0, 1] * za[..., 1],
                   Ra[..., 0, 0] * za[..., 1] - Ra[..., 1, 0] * za[..., 0]], axis=-1) / det[..., None]
    theta[active], R[active], z[active] = th, Ra, za
    lam_j = params.selection_forgetting
    # A residual counts at most half the force (10 N at least) in the law's choice: a transient
    # that no candidate explains (the first samples of a put-down) must not outweigh the rest.
    cap = np.maximum(0.5 * np.abs(y), 10.0)
    J[active] = lam_j * J[active] + np.minimum(np.where(w < 1.0, limit * limit, e * e), cap * cap)
    N[active] = lam_j * N[active] + 1.0
    return theta, R, z, J, N


def _physical(theta_c, n, nonlinear):
    """(K (N/m^n), damping: B_N (N s/m) or lambda (N s/m^(n+1))) from scaled coefficients."""
    return theta_c[..., 0] * D_SCALE**n, theta_c[..., 1] * D_SCALE ** ((n + 1.0) if nonlinear else 1.0)


def update_force_scale(Y, active, f_n, params: RegressionParams):
    """The forces' exponentially weighted sum of squares (F), forgotten as the residuals are."""
    Y = np.array(Y, float)
    Y[active] = params.selection_forgetting * Y[active] + np.asarray(f_n, float)[active] ** 2
    return Y


def normal_estimate(theta, R, J, N, params: RegressionParams, Y=None):
    """Per foot (arrays of F): K, damping, n, nonlinear, valid, sd_K_rel, sd_damping_rel, sd_n.
    `Y` (update_force_scale's, F): with it a law whose residual is not under `max_residual` of
    the force is not valid."""
    F = theta.shape[0]
    out = {k: np.zeros(F) for k in ("K", "damping", "n", "nonlinear", "valid", "sd_K", "sd_b", "sd_n")}
    for f in range(F):
        if N[f] <= 2.0:
            out["n"][f], out["sd_K"][f], out["sd_b"][f], out["sd_n"][f] = 1.0, np.inf, np.inf, np.inf
            continue
        Jm = J[f] / N[f]
        c = int(np.argmin(Jm))
        s2 = Jm[c]
        n, nonlinear = CANDIDATE_N[c], bool(CANDIDATE_NONLINEAR[c])
        K, b = _physical(theta[f, c], n, nonlinear)
        sd_n = 0.0
        if nonlinear and 1 < c < N_CANDIDATES - 1:
            j0, j1, j2 = Jm[c - 1], Jm[c], Jm[c + 1]
            step = N_GRID[1] - N_GRID[0]
            a = (j0 - 2.0 * j1 + j2) / (2.0 * step * step)  # J ~ J_min + a (n - n*)^2
            if a > 0:
                shift = float(np.clip((j0 - j2) / (2.0 * (j0 - 2.0 * j1 + j2)), -0.5, 0.5)) * step
                n = CANDIDATE_N[c] + shift
                nb = c + (1 if shift > 0 else -1)
                w = abs(shift) / step
                ks = [_physical(theta[f, k], CANDIDATE_N[k], True) for k in (c, nb)]
                if min(ks[0][0], ks[1][0]) > 0:
                    K = float(np.exp((1 - w) * np.log(ks[0][0]) + w * np.log(ks[1][0])))
                if min(ks[0][1], ks[1][1]) > 0:
                    b = float(np.exp((1 - w) * np.log(ks[0][1]) + w * np.log(ks[1][1])))
                sd_n = float(np.sqrt(max(j1, 1e-300) / (N[f] * a)))
            else:
                sd_n = step
        var = s2 * np.diag(np.linalg.inv(R[f, c]))
        sd_K = float(np.sqrt(var[0]) / abs(theta[f, c, 0])) if theta[f, c, 0] != 0 else np.inf
        sd_b = float(np.sqrt(var[1]) / abs(theta[f, c, 1])) if theta[f, c, 1] != 0 else np.inf
        out["K"][f], out["damping"][f], out["n"][f], out["nonlinear"][f] = K, b, n, float(nonlinear)
        out["sd_K"][f], out["sd_b"][f], out["sd_n"][f] = sd_K, sd_b, sd_n
        explained = Y is None or Y[f] <= 0.0 or np.sqrt(Jm[c] * N[f] / Y[f]) <= params.max_residual
        out["valid"][f] = float(N[f] >= params.min_samples and sd_K <= params.max_sd_K and K > 0 and explained)
    return out
