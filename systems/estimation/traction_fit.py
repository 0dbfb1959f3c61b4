"""The soil estimator's traction: each foot's friction coefficient, or the shear curve it
develops, from the ratio of its tangential to its normal force against its slip. Pure functions
of arrays (state in, state out).

Coulomb's law bounds every ratio r = |f_t| / f_n of a stance foot by mu, and a foot that slides
along the surface (tangential speed above `slip_speed`) is at its soil's limit. A soil whose
shear needs displacement to develop reaches that limit only after sliding: Janosi-Hanamoto's
|f_t| = (A c + f_n tan(phi)) (1 - exp(-j / K_j)) at a shear displacement j from the touchdown
point (a Bekker soil's K_j is centimetres and its cohesion A c tens of newtons; Coulomb's law is
c = 0, tan(phi) = mu and K_j ~ 0, a spring-damper soil's anchor). Per foot:
- each sample counts when it and the two before it carry at least the least load with the foot
  in the ground the robot sees (sinkage d > 0); its ratio and speed are the least of the three (a
  spike of the force observer at a touchdown is neither a ratio nor a slide). A foot above the
  ground carries nothing whatever its observer reads: flagged down 5-9 mm up on a trot on sand,
  the swing's reach and the leg's inertia read as 300 N and its last 13-16 mm of travel as a
  slide (mu 0.53 against 0.8); kicked up at 2.8 m/s on a slippery sand, as a ratio of 0.68 at
  mu 0.12. The touchdown point, the shear displacement's origin, is where the foot first enters
  the ground in its stance;
- per stance, the largest ratio of all its samples and of its samples sliding past `usable_slip`
  from the touchdown point (a slide of millimetres, a landing's skid or a shear spring's travel, is
  no limit: on sand, mu 0.8, under a pyramid that asks at most 0.6, feet slid millimetres at 0.57
  and read as the limit); over this stance and
  the last STANCES_KEPT, a slide at a ratio within `consistency` of the largest is Coulomb's
  (the foot slid at its limit) and makes the estimate a value; otherwise (no slide, or a foot that
  moved at a ratio well below what it held elsewhere: a put-down settling, a soft shear spring's
  travel) the largest ratio is a lower bound;
- the sliding samples (j, f_n, |f_t|) fit the shear curve: for each K_j of a grid, the least
  squares of |f_t| on [g, f_n g], g = 1 - exp(-j / K_j), give A c and tan(phi), the residual
  choosing K_j; the sums forget a stance's worth by `stance_forgetting` at each lift-off. The
  curve is reported (its K_j, `shear_K`), not used for mu: a foot slides below its limit too (a
  soft shear spring's travel, loose clay's), and a fit over those samples puts mu at a third of
  the truth (measured: 0.22-0.30 against 0.8 on loose clay), where the largest ratio gives 0.80;
- the usable traction: the largest ratio held under a stance's load (`usable_load` of half the
  weight) within `usable_slip` (1 cm) of the touchdown point, a value where the foot slid past it
  in `far_stances` (2) of this stance and the kept ones (a soil's limit, not one stance's) (what a controller may ask without the foot sliding further: on a Janosi soil of K_j = 1 cm,
  63 % of its traction; on a spring-damper soil, mu). A usable traction under `consistency_floor`
  of mu is no figure of the soil's shear but of a stance loaded late, after a light touchdown
  slide (measured: 0.08 on a sand slope, where mu was 0.8, and the trot fell on it): it is
  reported as a bound.
A softer soil is seen within STANCES_KEPT + 1 stances.
"""

import dataclasses
import math

import numpy as np

try:  # numba is the `fast` extra; without it the kernel is plain Python (slow, same results)
    from numba import njit
except ImportError:  # pragma: no cover - exercised where numba is absent
    def njit(*args, **kwargs):
        return (lambda f: f) if not args or not callable(args[0]) else args[0]

SHEAR_K = np.array([2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2])  # m, the shear curve's K_j grid
STANCES_KEPT = 2
_SCALARS = ("r1", "r2", "v1", "v2", "cur_max", "cur_slid", "cur_use", "cur_far", "in_stance", "p0x", "p0y",

            "s_tt", "count", *(f"max{k}" for k in range(STANCES_KEPT)), *(f"slid{k}" for k in range(STANCES_KEPT)),
            *(f"use{k}" for k in range(STANCES_KEPT)), *(f"far{k}" for k in range(STANCES_KEPT)))
_SUMS = ("s_gg", "s_gf", "s_ff", "b_g", "b_f")  # per K_j: sum g^2, g^2 f_n, (g f_n)^2, g |f_t|, g f_n |f_t|
FIELDS = _SCALARS + tuple(f"{name}{k}" for name in _SUMS for k in range(len(SHEAR_K)))
_R = {name: i for i, name in enumerate(FIELDS)}
_NK = len(SHEAR_K)


@dataclasses.dataclass(frozen=True)
class TractionParams:
    slip_speed: float = 0.02  # m/s, a stance foot sliding faster slips
    load: float = 0.3  # of a quarter of the weight: the least normal force of a sample
    stance_forgetting: float = 0.5  # the shear fit's sums kept at each lift-off
    consistency: float = 0.9  # a slide at this share of the largest ratio or more is at the limit
    usable_slip: float = 0.01  # m, the slip within which the usable traction is measured
    usable_load: float = 0.5  # of half the weight (a trot's stance foot): the usable traction's least load
    consistency_floor: float = 0.5  # a usable traction below this share of mu is a bound
    far_stances: int = 2  # of this stance and the kept ones, that slid past the slip: a value
    min_fit_samples: float = 10.0  # sliding samples (weighted) before the fit gives mu
    ridge: float = 1e-6  # relative regularization of the fit's normal equations


def initial_traction(n_feet: int):
    """(F, len(FIELDS)): no stance seen."""
    return np.zeros((n_feet, len(FIELDS)))


def update_traction(state, stance, loaded, f_n, f_t, speed, p_xy, params: TractionParams, heavy=None,
                    in_ground=None):
    """One sample per foot: `stance` (F bools), `loaded` (F bools: above the least load), the
    normal and tangential force f_n, f_t (N), tangential `speed` (m/s) and the foot's point p_xy
    (F x 2, m); `heavy` (F bools, default `loaded`): the samples whose ratio counts for the usable
    traction (a stance's full load: at a light one a cohesive soil's ratio A c / f_n + tan(phi)
    is larger than the load it must carry allows); `in_ground` (F bools, default all): the foot
    is at or below the ground the robot sees. Returns the new state (`foot_traction` per foot)."""
    heavy = loaded if heavy is None else heavy
    in_ground = np.ones(len(stance), bool) if in_ground is None else in_ground
    s = np.array(state, float)
    prm = traction_array(params)
    p_xy = np.asarray(p_xy, float)
    for f in range(s.shape[0]):
        foot_traction(s[f], bool(stance[f]), bool(loaded[f]), bool(heavy[f]), float(f_n[f]), float(f_t[f]),
                      float(speed[f]), p_xy[f, 0], p_xy[f, 1], prm, bool(in_ground[f]))
    return s


_I_R1, _I_R2, _I_V1, _I_V2 = _R["r1"], _R["r2"], _R["v1"], _R["v2"]
_I_MAX, _I_SLID, _I_USE, _I_FAR = _R["cur_max"], _R["cur_slid"], _R["cur_use"], _R["cur_far"]
_I_IN, _I_P0X, _I_P0Y, _I_STT, _I_COUNT = _R["in_stance"], _R["p0x"], _R["p0y"], _R["s_tt"], _R["count"]
# per kept figure (max, slid, use, far): its column in stance k = 0..STANCES_KEPT-1, and the current's
_KEPT = np.array([[_R[f"{name}{k}"] for k in range(STANCES_KEPT)] for name in ("max", "slid", "use", "far")], np.int64)
_CURRENT = np.array([_I_MAX, _I_SLID, _I_USE, _I_FAR], np.int64)
_SUM0 = len(_SCALARS)  # the shear sums' first column; sum m of K_j k at _SUM0 + m * _NK + k


@njit(cache=True)
def foot_traction(s, stance, loaded, heavy, f_n, f_t, speed, px, py, prm, in_ground=True):
    """One foot's sample (update_traction's, in place on its row s; prm: traction_array)."""
    slip_speed, stance_forgetting, usable_slip = prm[0], prm[1], prm[2]
    if not stance:
        # in_stance: 0 in swing, 0.5 flagged down but not yet in the ground, 1 in it
        if s[_I_IN] > 0.5:  # the stance just ended: keep its figures (one that never met the ground is none)
            for m in range(4):
                for k in range(STANCES_KEPT - 1, 0, -1):
                    s[_KEPT[m, k]] = s[_KEPT[m, k - 1]]
                s[_KEPT[m, 0]] = s[_CURRENT[m]]
            s[_I_STT] *= stance_forgetting
            s[_I_COUNT] *= stance_forgetting
            for c in range(_SUM0, s.shape[0]):
                s[c] *= stance_forgetting
        s[_I_MAX], s[_I_SLID], s[_I_USE], s[_I_FAR], s[_I_IN] = 0.0, 0.0, 0.0, 0.0, 0.0
        s[_I_R1], s[_I_R2], s[_I_V1], s[_I_V2] = -1.0, -1.0, -1.0, -1.0
        return
    if s[_I_IN] < 0.75:  # flagged down, not yet in the ground: the shear displacement's origin
        s[_I_P0X], s[_I_P0Y] = px, py
        s[_I_IN] = 1.0 if in_ground else 0.5
    loaded = loaded and in_ground  # a foot above the ground carries nothing, whatever its observer reads
    r = f_t / f_n if loaded else -1.0
    v = speed if loaded else -1.0
    r_f = min(r, s[_I_R1], s[_I_R2])
    v_f = min(v, s[_I_V1], s[_I_V2])
    s[_I_R2], s[_I_R1], s[_I_V2], s[_I_V1] = s[_I_R1], r, s[_I_V1], v
    if r_f < 0.0:
        return
    s[_I_MAX] = max(s[_I_MAX], r_f)
    j = math.hypot(px - s[_I_P0X], py - s[_I_P0Y])  # m, from touchdown
    if heavy and j <= usable_slip:  # the usable traction: loaded, within the slip
        s[_I_USE] = max(s[_I_USE], r_f)
    if v_f > slip_speed and j > usable_slip:
        s[_I_FAR] = 1.0
        s[_I_SLID] = max(s[_I_SLID], r_f)  # the largest ratio sliding past the slip
    if v_f > slip_speed:
        s[_I_STT] += f_t * f_t
        s[_I_COUNT] += 1.0
        for k in range(_NK):
            g = 1.0 - math.exp(-j / SHEAR_K[k])
            s[_SUM0 + k] += g * g  # s_gg
            s[_SUM0 + _NK + k] += g * g * f_n  # s_gf
            s[_SUM0 + 2 * _NK + k] += (g * f_n) ** 2  # s_ff
            s[_SUM0 + 3 * _NK + k] += g * f_t  # b_g
            s[_SUM0 + 4 * _NK + k] += g * f_n * f_t  # b_f


@njit(cache=True)
def foot_shear_fit(s, ridge):
    """(A c (N), tan(phi), K_j (m)) of the best K_j of one foot's row s, or nans where it never slid."""
    if s[_I_COUNT] <= 0:
        return np.nan, np.nan, np.nan
    best, best_res, best_ac, best_tp = 0, np.inf, 0.0, 0.0
    for k in range(_NK):
        gg, gf, ff = s[_SUM0 + k], s[_SUM0 + _NK + k], s[_SUM0 + 2 * _NK + k]
        bg, bf = s[_SUM0 + 3 * _NK + k], s[_SUM0 + 4 * _NK + k]
        a11, a22 = gg * (1.0 + ridge) + 1e-12, ff * (1.0 + ridge) + 1e-12  # each column's own scale
        det = a11 * a22 - gf * gf
        ac, tp = (a22 * bg - gf * bf) / det, (a11 * bf - gf * bg) / det
        residual = s[_I_STT] - (ac * bg + tp * bf)
        if residual < best_res:
            best, best_res, best_ac, best_tp = k, residual, ac, tp
    return best_ac, best_tp, SHEAR_K[best]


def shear_fit(state, params: TractionParams):
    """Per foot: (A c (N), tan(phi), K_j (m)) of the best K_j, or nans where no foot slid."""
    fits = np.array([foot_shear_fit(np.asarray(row, float), params.ridge) for row in state]).reshape(-1, 3)
    return fits[:, 0], fits[:, 1], fits[:, 2]


def traction_array(params: TractionParams) -> np.ndarray:
    """The parameters the compiled steps read, as floats (in this order)."""
    return np.array([params.slip_speed, params.stance_forgetting, params.usable_slip, params.consistency,
                     params.min_fit_samples, params.ridge, params.consistency_floor, params.far_stances])


@njit(cache=True)
def foot_traction_estimate(s, prm, out):
    """One foot's traction_estimate into out: (mu, is_bound, spread, shear_K, usable, usable_is_bound)."""
    consistency, min_fit, ridge, floor, far_stances = prm[3], prm[4], prm[5], prm[6], prm[7]
    largest, sliding, usable = s[_I_MAX], s[_I_SLID], s[_I_USE]
    far = 1.0 if s[_I_FAR] > 0.5 else 0.0
    for k in range(STANCES_KEPT):
        largest, sliding = max(largest, s[_KEPT[0, k]]), max(sliding, s[_KEPT[1, k]])
        usable = max(usable, s[_KEPT[2, k]])
        far += 1.0 if s[_KEPT[3, k]] > 0.5 else 0.0
    is_bound = not (sliding > 0.0 and sliding >= consistency * largest)
    smallest = largest
    for k in range(STANCES_KEPT + 1):
        m = s[_I_MAX] if k == 0 else s[_KEPT[0, k - 1]]
        if m > 0:
            smallest = min(smallest, m)
    _, _, K_j = foot_shear_fit(s, ridge)
    fitted = s[_I_COUNT] >= min_fit and math.isfinite(K_j)
    far_value = far >= far_stances and usable >= floor * largest
    out[0], out[1], out[2] = largest, 1.0 if is_bound else 0.0, 0.0 if is_bound else largest - smallest
    out[3], out[4], out[5] = K_j if fitted else 0.0, usable, 0.0 if far_value else 1.0


def traction_estimate(state, params: TractionParams):
    """(mu, is_bound, spread, shear_K, usable, usable_is_bound), each (F), over this stance and
    the kept ones: mu the largest filtered ratio (no ratio exceeds mu), a value where one of them
    slid at the limit, else a lower bound; the spread the range of the stances' largest ratios (0
    for a bound); shear_K the shear fit's K_j once it holds `min_fit_samples` sliding samples
    (else 0); usable the largest ratio held under load within `usable_slip` of the touchdown
    point, a value where the loaded foot slid past it (the soil gave no more within that slip),
    else a lower bound."""
    rows = np.zeros((len(state), 6))
    prm = traction_array(params)
    for f in range(len(state)):
        foot_traction_estimate(np.asarray(state[f], float), prm, rows[f])
    bound, usable_bound = rows[:, 1] > 0.5, rows[:, 5] > 0.5
    return rows[:, 0], bound, rows[:, 2], rows[:, 3], rows[:, 4], usable_bound
