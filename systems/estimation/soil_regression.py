"""The soil estimator's normal-law regression, as pure functions of arrays (state in, state out).

Per foot, a bank of recursive least squares (RLS) with forgetting, one per candidate law: eq. 3
(linear, n = 1, damper B d_dot) and eq. 4 on a grid of exponents (damper lambda d^n d_dot). Each
fits the two coefficients of
    f_n = K d^n + b g(d) d_dot+,    g = 1 (eq. 3) or d^n (eq. 4),  d_dot+ = max(d_dot, 0)
(the damper acts only while the foot penetrates, as the law says), in scaled units (d in mm,
d_dot in mm/s) so that the information matrix stays well conditioned. The candidates' a-priori
(predictive) squared residuals, forgotten more slowly (whole loading cycles), choose the law:
the best candidate (eq. 4 only where it beats eq. 3 by `parsimony`), and for eq. 4 a parabola
through the residuals of its neighbours gives n, with ln K and ln lambda interpolated at that n
(a narrow band of depths makes ln K_c linear in n_c). Variances: sigma^2 P per coefficient
(sigma^2 the best candidate's mean residual, P the inverse information); for n, from the
parabola's curvature, sd_n = sqrt(J_min / (N_eff a)); a best law at the grid's edge (n = 0.3 or
2.5) has no parabola, its n is a bound (sd_n infinite) and the law is never valid. The
forgetting is directional (see `update_normal`): no wind-up in a direction the data stop
exciting. A change of soil under a foot
(its best law's prediction off by 50 % for 20 ms) resets that foot's banks (`foot_reset`).
"""

import dataclasses
import math

import numpy as np

try:  # numba is the `fast` extra; without it the kernels are plain Python (slow, same results)
    from numba import njit
except ImportError:  # pragma: no cover - exercised where numba is absent
    def njit(*args, **kwargs):
        return (lambda f: f) if not args or not callable(args[0]) else args[0]

# The exponents eq. 4 is fitted on: Wong's soils run n = 0.5-1.6 (clayey soil to snow), inside the
# grid; a best law at an edge has its minimum at or beyond it, so its n is not resolved (see
# foot_estimate: such a law is reported, never valid).
N_GRID = np.round(np.arange(0.3, 2.5001, 0.05), 10)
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
    # Eq. 4 is chosen over eq. 3 only where its best exponent's residual is under this share of
    # eq. 3's: eq. 4 has one parameter more (n), and at a stiff soil's micrometres of sinkage a
    # band of exponents fits the same forces (measured on gravel x 10, linear: n 0.90-0.995 taken,
    # K_N 50-74 % off in its units, the damper in another's).
    parsimony: float = 0.7


def initial_normal(n_feet: int, p0: float):
    """(theta (F, C, 2), R (F, C, 2, 2), z (F, C, 2), J (F, C), N (F)): the banks before any data
    (coefficients, information matrix and vector, residuals, effective samples)."""
    theta = np.zeros((n_feet, N_CANDIDATES, 2))
    R = np.broadcast_to(np.eye(2) / p0, (n_feet, N_CANDIDATES, 2, 2)).copy()
    return theta, R, np.zeros_like(theta), np.zeros((n_feet, N_CANDIDATES)), np.zeros(n_feet)


def regression_array(params: RegressionParams) -> np.ndarray:
    """The parameters the compiled steps read, as floats (in this order)."""
    return np.array([params.forgetting, params.selection_forgetting, params.p0, params.min_force, params.huber,
                     params.reset_error, params.reset_samples, params.min_samples, params.max_sd_K,
                     params.max_residual, params.parsimony])


_NONLINEAR = CANDIDATE_NONLINEAR.astype(np.float64)


@njit(cache=True)
def _phi(d, d_dot, c):
    """Candidate c's regressor phi = (d^n, g(d) d_dot+) (2 floats, scaled units) at (d, d_dot)."""
    ds = max(d, 0.0) * D_SCALE
    dn = ds ** CANDIDATE_N[c]
    g = dn if _NONLINEAR[c] != 0.0 else 1.0
    return dn, g * max(d_dot, 0.0) * D_SCALE


@njit(cache=True)
def best_candidate(J, f, parsimony):
    """Foot f's law: the eq. 4 exponent of least residual J (the argmin of J / N: N is the foot's,
    the same for every candidate) where its J is under `parsimony` times eq. 3's, else eq. 3
    (candidate 0)."""
    c = 1
    for k in range(2, J.shape[1]):
        if J[f, k] < J[f, c]:
            c = k
    return c if J[f, c] < parsimony * J[f, 0] else 0


@njit(cache=True)
def foot_reset(theta, R, z, J, N, misses, f, d, d_dot, y, prm):
    """The change detector on foot f's sample (d, d_dot, y = f_n), in place: whether the best
    candidate's a-priori error exceeds `reset_error` of the force; `misses` counts such samples in
    a row; at `reset_samples` the foot's banks go back to the prior."""
    p0, reset_error, reset_samples, min_samples = prm[2], prm[5], prm[6], prm[7]
    if N[f] <= min_samples:
        return
    c = best_candidate(J, f, prm[10])
    a, b = _phi(d, d_dot, c)
    e = y - (a * theta[f, c, 0] + b * theta[f, c, 1])
    misses[f] = misses[f] + 1.0 if abs(e) > reset_error * abs(y) else 0.0
    if misses[f] >= reset_samples:
        theta[f] = 0.0
        R[f] = 0.0
        for k in range(R.shape[1]):
            R[f, k, 0, 0] = 1.0 / p0
            R[f, k, 1, 1] = 1.0 / p0
        z[f] = 0.0
        J[f] = 0.0
        N[f], misses[f] = 0.0, 0.0


@njit(cache=True)
def foot_update(theta, R, z, J, N, f, d, d_dot, y, prm):
    """One least-squares step of foot f's candidates on its sample (d, d_dot, y = f_n), in place
    (update_normal's)."""
    lam, lam_j, huber, min_samples = prm[0], prm[1], prm[4], prm[7]
    n_f = N[f]
    for c in range(theta.shape[1]):
        a, b = _phi(d, d_dot, c)
        t0, t1 = theta[f, c, 0], theta[f, c, 1]
        r00, r01, r10, r11 = R[f, c, 0, 0], R[f, c, 0, 1], R[f, c, 1, 0], R[f, c, 1, 1]
        z0, z1 = z[f, c, 0], z[f, c, 1]
        e = y - (a * t0 + b * t1)  # a-priori residual
        g0, g1 = r00 * a + r01 * b, r10 * a + r11 * b  # R phi
        q = max(a * g0 + b * g1, 1e-300)
        k = (1.0 - lam) / q
        r00, r01, r10, r11 = r00 - k * g0 * g0, r01 - k * g0 * g1, r10 - k * g1 * g0, r11 - k * g1 * g1
        s = k * (g0 * t0 + g1 * t1)
        z0, z1 = z0 - s * g0, z1 - s * g1
        limit = huber * math.sqrt(J[f, c] / max(n_f, 1e-12))
        w = 1.0
        if n_f > min_samples and abs(e) > limit:
            w = limit / max(abs(e), 1e-300)
        r00, r01, r10, r11 = r00 + w * a * a, r01 + w * a * b, r10 + w * b * a, r11 + w * b * b
        z0, z1 = z0 + w * y * a, z1 + w * y * b
        det = r00 * r11 - r01 * r10
        # Solved only where the information resolves both directions: the first sample after a
        # reset, deep in a soft soil (phi ~ 1e5), makes R = I / p0 + phi phi^T, whose determinant
        # (|phi|^2 / p0) is lost to rounding against r00 r11 (measured: det = 0 exactly, 88 mm deep
        # in dry sand); theta then keeps its value until a second direction comes.
        if det > 1e-12 * r00 * r11:
            theta[f, c, 0], theta[f, c, 1] = (r11 * z0 - r01 * z1) / det, (r00 * z1 - r10 * z0) / det
        R[f, c, 0, 0], R[f, c, 0, 1], R[f, c, 1, 0], R[f, c, 1, 1] = r00, r01, r10, r11
        z[f, c, 0], z[f, c, 1] = z0, z1
        # A residual counts at most half the force (10 N at least) in the law's choice: a transient
        # that no candidate explains (the first samples of a put-down) must not outweigh the rest.
        cap = max(0.5 * abs(y), 10.0)
        J[f, c] = lam_j * J[f, c] + min(limit * limit if w < 1.0 else e * e, cap * cap)
    N[f] = lam_j * n_f + 1.0


def update_normal(theta, R, z, J, N, active, d, d_dot, f_n, params: RegressionParams):
    """One least-squares step of every candidate on the feet flagged `active` (F bools) with their
    sample (d, d_dot, f_n); returns the new (theta, R, z, J, N) (the inputs are not changed).

    Directional forgetting, in information form: before a sample with regressor phi the
    information along phi is scaled by `forgetting` (R -= (1 - lambda) R phi phi^T R / phi^T R phi,
    z likewise, so theta is unchanged), then the sample is added (R += w phi phi^T, z += w phi f,
    w Huber's weight of its a-priori residual: a sample beyond `huber` residual scales, a hard
    impact where the soil's implicit step is furthest from its law, is taken at that many scales).
    Information in a direction the data stop exciting (the damper, while the foot stands still)
    is kept until new data excite it; what they do excite follows a new soil within ~1 / (1 -
    lambda) samples."""
    out = [np.array(a, float) for a in (theta, R, z, J, N)]
    prm = regression_array(params)
    for f in np.flatnonzero(active):
        foot_update(*out, int(f), float(d[f]), float(d_dot[f]), float(f_n[f]), prm)
    return tuple(out)


_STEP = float(N_GRID[1] - N_GRID[0])
ESTIMATE_KEYS = ("K", "damping", "n", "nonlinear", "valid", "sd_K", "sd_b", "sd_n")


@njit(cache=True)
def _physical(t0, t1, n, nonlinear):
    """(K (N/m^n), damping: B_N (N s/m) or lambda (N s/m^(n+1))) from scaled coefficients."""
    return t0 * D_SCALE**n, t1 * D_SCALE ** ((n + 1.0) if nonlinear else 1.0)


@njit(cache=True)
def foot_estimate(theta, R, J, N, Y, f, prm, out):
    """Foot f's law into out (ESTIMATE_KEYS' order; prm: regression_array; Y[f] <= 0: the
    residual's share unchecked): see normal_estimate."""
    min_samples, max_sd_K, max_residual = prm[7], prm[8], prm[9]
    if N[f] <= 2.0:
        out[0], out[1], out[2], out[3], out[4], out[5], out[6], out[7] = 0.0, 0.0, 1.0, 0.0, 0.0, np.inf, np.inf, np.inf
        return
    c = best_candidate(J, f, prm[10])
    s2 = J[f, c] / N[f]
    n, nonlinear = CANDIDATE_N[c], _NONLINEAR[c] != 0.0
    K, b = _physical(theta[f, c, 0], theta[f, c, 1], n, nonlinear)
    sd_n = 0.0
    if nonlinear and 1 < c < N_CANDIDATES - 1:
        j0, j1, j2 = J[f, c - 1] / N[f], s2, J[f, c + 1] / N[f]
        a = (j0 - 2.0 * j1 + j2) / (2.0 * _STEP * _STEP)  # J ~ J_min + a (n - n*)^2
        if a > 0:
            shift = min(max((j0 - j2) / (2.0 * (j0 - 2.0 * j1 + j2)), -0.5), 0.5) * _STEP
            n = CANDIDATE_N[c] + shift
            nb = c + (1 if shift > 0 else -1)
            w = abs(shift) / _STEP
            K0, b0 = _physical(theta[f, c, 0], theta[f, c, 1], CANDIDATE_N[c], True)
            K1, b1 = _physical(theta[f, nb, 0], theta[f, nb, 1], CANDIDATE_N[nb], True)
            if min(K0, K1) > 0:
                K = math.exp((1 - w) * math.log(K0) + w * math.log(K1))
            if min(b0, b1) > 0:
                b = math.exp((1 - w) * math.log(b0) + w * math.log(b1))
            sd_n = math.sqrt(max(j1, 1e-300) / (N[f] * a))
        else:
            sd_n = _STEP
    elif nonlinear:  # the grid's edge: the residuals may still fall beyond it, so n is a bound
        sd_n = np.inf
    det = R[f, c, 0, 0] * R[f, c, 1, 1] - R[f, c, 0, 1] * R[f, c, 1, 0]  # diag(R^-1) = (R11, R00) / det
    sd_K = math.sqrt(s2 * R[f, c, 1, 1] / det) / abs(theta[f, c, 0]) if theta[f, c, 0] != 0 else np.inf
    sd_b = math.sqrt(s2 * R[f, c, 0, 0] / det) / abs(theta[f, c, 1]) if theta[f, c, 1] != 0 else np.inf
    explained = Y[f] <= 0.0 or math.sqrt(s2 * N[f] / Y[f]) <= max_residual
    valid = N[f] >= min_samples and sd_K <= max_sd_K and K > 0 and explained and sd_n < np.inf
    out[0], out[1], out[2], out[3] = K, b, n, 1.0 if nonlinear else 0.0
    out[4], out[5], out[6], out[7] = 1.0 if valid else 0.0, sd_K, sd_b, sd_n


def normal_estimate(theta, R, J, N, params: RegressionParams, Y=None):
    """Per foot (arrays of F): K, damping, n, nonlinear, valid, sd_K_rel, sd_damping_rel, sd_n
    (ESTIMATE_KEYS). `Y` (F: the forces' sum of squares, forgotten as the residuals are:
    estimator_step's): with it a law whose residual is not under `max_residual` of the force is
    not valid."""
    F = theta.shape[0]
    rows = np.zeros((F, len(ESTIMATE_KEYS)))
    Y = np.zeros(F) if Y is None else np.asarray(Y, float)
    prm = regression_array(params)
    for f in range(F):
        foot_estimate(theta, R, J, np.asarray(N, float), Y, f, prm, rows[f])
    return {k: rows[:, i] for i, k in enumerate(ESTIMATE_KEYS)}
