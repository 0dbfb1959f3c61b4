"""The soil estimator's traction: each foot's friction coefficient, or the shear curve it
develops, from the ratio of its tangential to its normal force against its slip. Pure functions
of arrays (state in, state out).

Coulomb's law bounds every ratio r = |f_t| / f_n of a stance foot by mu, and a foot that slides
along the surface (tangential speed above `slip_speed`) is at its soil's limit. A soil whose
shear needs displacement to develop reaches that limit only after sliding: Janosi-Hanamoto's
|f_t| = (A c + f_n tan(phi)) (1 - exp(-j / K_j)) at a shear displacement j from the touchdown
point (a Bekker soil's K_j is centimetres and its cohesion A c tens of newtons; Coulomb's law is
c = 0, tan(phi) = mu and K_j ~ 0, a spring-damper soil's anchor). Per foot:
- each sample counts when it and the two before it carry at least the least load; its ratio and
  speed are the least of the three (a spike of the force observer at a touchdown is neither a
  ratio nor a slide);
- per stance, the largest ratio of all its samples and of its sliding ones; over this stance and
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

import numpy as np

SHEAR_K = np.array([2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2])  # m, the shear curve's K_j grid
STANCES_KEPT = 2
_SCALARS = ("r1", "r2", "v1", "v2", "cur_max", "cur_slid", "cur_use", "cur_far", "in_stance", "p0x", "p0y",

            "s_tt", "count", *(f"max{k}" for k in range(STANCES_KEPT)), *(f"slid{k}" for k in range(STANCES_KEPT)),
            *(f"use{k}" for k in range(STANCES_KEPT)), *(f"far{k}" for k in range(STANCES_KEPT)))
_SUMS = ("s_gg", "s_gf", "s_ff", "b_g", "b_f")  # per K_j: sum g^2, g^2 f_n, (g f_n)^2, g |f_t|, g f_n |f_t|
FIELDS = _SCALARS + tuple(f"{name}{k}" for name in _SUMS for k in range(len(SHEAR_K)))
_R = {name: i for i, name in enumerate(FIELDS)}
_NK = len(SHEAR_K)
_SUM = {name: slice(len(_SCALARS) + m * _NK, len(_SCALARS) + (m + 1) * _NK) for m, name in enumerate(_SUMS)}
_ALL_SUMS = slice(len(_SCALARS), len(FIELDS))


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


def update_traction(state, stance, loaded, f_n, f_t, speed, p_xy, params: TractionParams, heavy=None):
    """One sample per foot: `stance` (F bools), `loaded` (F bools: above the least load), the
    normal and tangential force f_n, f_t (N), tangential `speed` (m/s) and the foot's point p_xy
    (F x 2, m); `heavy` (F bools, default `loaded`): the samples whose ratio counts for the usable
    traction (a stance's full load: at a light one a cohesive soil's ratio A c / f_n + tan(phi)
    is larger than the load it must carry allows). Returns the new state."""
    heavy = loaded if heavy is None else heavy
    s = state.copy()
    R = _R
    for f in range(s.shape[0]):
        if not stance[f]:
            if s[f, R["in_stance"]] > 0.5:  # the stance just ended: keep its figures
                for name in ("max", "slid", "use", "far"):
                    for k in range(STANCES_KEPT - 1, 0, -1):
                        s[f, R[f"{name}{k}"]] = s[f, R[f"{name}{k - 1}"]]
                    s[f, R[f"{name}0"]] = s[f, R[{"max": "cur_max", "slid": "cur_slid"}.get(name, f"cur_{name}")]]
                s[f, [R["s_tt"], R["count"]]] *= params.stance_forgetting
                s[f, _ALL_SUMS] *= params.stance_forgetting
            s[f, [R["cur_max"], R["cur_slid"], R["cur_use"], R["cur_far"], R["in_stance"]]] = 0.0
            s[f, [R["r1"], R["r2"], R["v1"], R["v2"]]] = -1.0
            continue
        if s[f, R["in_stance"]] < 0.5:  # touchdown: the shear displacement's origin
            s[f, R["p0x"]], s[f, R["p0y"]] = p_xy[f]
        s[f, R["in_stance"]] = 1.0
        r = float(f_t[f] / f_n[f]) if loaded[f] else -1.0
        v = float(speed[f]) if loaded[f] else -1.0
        r_f = min(r, s[f, R["r1"]], s[f, R["r2"]])
        v_f = min(v, s[f, R["v1"]], s[f, R["v2"]])
        s[f, R["r2"]], s[f, R["r1"]], s[f, R["v2"]], s[f, R["v1"]] = s[f, R["r1"]], r, s[f, R["v1"]], v
        if r_f < 0.0:
            continue
        s[f, R["cur_max"]] = max(s[f, R["cur_max"]], r_f)
        j = float(np.hypot(p_xy[f][0] - s[f, R["p0x"]], p_xy[f][1] - s[f, R["p0y"]]))  # m, from touchdown
        if heavy[f] and j <= params.usable_slip:  # the usable traction: loaded, within the slip
            s[f, R["cur_use"]] = max(s[f, R["cur_use"]], r_f)
        if v_f > params.slip_speed and j > params.usable_slip:
            s[f, R["cur_far"]] = 1.0
        if v_f > params.slip_speed:
            s[f, R["cur_slid"]] = max(s[f, R["cur_slid"]], r_f)  # the largest sliding ratio
            g = 1.0 - np.exp(-j / SHEAR_K)
            fn, ft = float(f_n[f]), float(f_t[f])
            s[f, R["s_tt"]] += ft * ft
            s[f, R["count"]] += 1.0
            s[f, _SUM["s_gg"]] += g * g
            s[f, _SUM["s_gf"]] += g * g * fn
            s[f, _SUM["s_ff"]] += (g * fn) ** 2
            s[f, _SUM["b_g"]] += g * ft
            s[f, _SUM["b_f"]] += g * fn * ft
    return s


def shear_fit(state, params: TractionParams):
    """Per foot: (A c (N), tan(phi), K_j (m)) of the best K_j, or nans where no foot slid."""
    gg, gf, ff = state[:, _SUM["s_gg"]], state[:, _SUM["s_gf"]], state[:, _SUM["s_ff"]]
    bg, bf = state[:, _SUM["b_g"]], state[:, _SUM["b_f"]]
    a11, a22 = gg * (1.0 + params.ridge) + 1e-12, ff * (1.0 + params.ridge) + 1e-12  # each column's own scale
    det = a11 * a22 - gf * gf
    ac = (a22 * bg - gf * bf) / det
    tp = (a11 * bf - gf * bg) / det
    residual = state[:, [_R["s_tt"]]] - (ac * bg + tp * bf)
    best = np.argmin(residual, axis=1)
    rows = np.arange(state.shape[0])
    slid = state[:, _R["count"]] > 0
    return (np.where(slid, ac[rows, best], np.nan), np.where(slid, tp[rows, best], np.nan),
            np.where(slid, SHEAR_K[best], np.nan))


def traction_estimate(state, params: TractionParams):
    """(mu, is_bound, spread, shear_K, usable, usable_is_bound), each (F), over this stance and
    the kept ones: mu the largest filtered ratio (no ratio exceeds mu), a value where one of them
    slid at the limit, else a lower bound; the spread the range of the stances' largest ratios (0
    for a bound); shear_K the shear fit's K_j once it holds `min_fit_samples` sliding samples
    (else 0); usable the largest ratio held under load within `usable_slip` of the touchdown
    point, a value where the loaded foot slid past it (the soil gave no more within that slip),
    else a lower bound."""
    R = _R
    cols = [R["cur_max"], *(R[f"max{k}"] for k in range(STANCES_KEPT))]
    slid = [R["cur_slid"], *(R[f"slid{k}"] for k in range(STANCES_KEPT))]
    maxima = state[:, cols]
    largest = maxima.max(axis=1)
    sliding = state[:, slid].max(axis=1)
    is_bound = ~((sliding > 0.0) & (sliding >= params.consistency * largest))
    spread = np.where(is_bound, 0.0, largest - np.where(maxima > 0, maxima, largest[:, None]).min(axis=1))
    _, _, K_j = shear_fit(state, params)
    fitted = (state[:, R["count"]] >= params.min_fit_samples) & np.isfinite(K_j)
    usable = state[:, [R["cur_use"], *(R[f"use{k}"] for k in range(STANCES_KEPT))]].max(axis=1)
    far = (state[:, [R["cur_far"], *(R[f"far{k}"] for k in range(STANCES_KEPT))]] > 0.5).sum(axis=1) >= params.far_stances
    far &= usable >= params.consistency_floor * largest
    return largest, is_bound, spread, np.where(fitted, np.nan_to_num(K_j), 0.0), usable, ~far
