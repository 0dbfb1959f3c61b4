"""The soil estimate against the truth, afterwards: what the SoilEstimator learnt (its
`soil_estimate` log, systems.soil.soil_estimate's layout) beside the soil the scene really had.
The controllers never see any of this.

- `SoilTruth`: the comparable figures of a soil: the spring-damper law's K_N, damping (B_N, or
  eq. 4's lambda as the station resolved it), n and friction; a Bekker soil has no spring-damper
  law to compare (its normal figures are None) and its traction coefficient at half the weight
  (a trot's stance pair) stands for mu.
- `estimate_error`: one foot's estimate against a truth: relative errors of K_N and damping, the
  exponent's and mu's absolute errors, or for a bound whether it is a correct one (at most the
  truth).
- `at_stance_end`: the estimate at the end of each foot's k-th stance from a time on.
- `reconvergence`: after a foot first stands on another soil region, the time until its stiffness
  estimate is within a tolerance and stays there while it stands in that region.
- `region_estimates`: per soil region, the median estimate over the stances that ended in it.
"""

import dataclasses
from typing import Optional

import numpy as np

from locosoil.models.robots.robot import LEG_NAMES
from locosoil.systems.soil.contact_state import foot_position
from locosoil.systems.soil.soil_estimate import F, foot_rows


@dataclasses.dataclass(frozen=True)
class SoilTruth:
    name: str
    K_N: Optional[float]  # N/m^n
    damping: Optional[float]  # N s/m (eq. 3) or N s/m^(n+1) (eq. 4)
    n: Optional[float]
    nonlinear: Optional[bool]
    mu: float  # friction coefficient (a Bekker soil: its traction coefficient)

    @staticmethod
    def Of(soil, law, weight: float) -> "SoilTruth":
        """The truth of `soil` with its resolved `law` (SoilLaw, or a Bekker soil's); `weight` (N)
        the robot's, for a Bekker soil's traction coefficient at half of it."""
        if hasattr(soil, "traction_coefficient"):
            return SoilTruth(soil.name, None, None, None, None, float(soil.traction_coefficient(weight / 2)))
        return SoilTruth(soil.name, float(law.K_N), float(law.damping), float(law.n), bool(law.nonlinear), float(law.mu))


def StationTruths(info, plant) -> list:
    """The truths of a station's soils (its StationInfo): region 0 the terrain's, then each patch's;
    the weight from `plant`'s total mass."""
    weight = 9.81 * plant.CalcTotalMass(plant.CreateDefaultContext())
    soils = [(info.soil, info.law)] + (list(zip(info.ground.soils, info.ground.laws)) if info.ground is not None else [])
    return [SoilTruth.Of(s, law, weight) for s, law in soils]


def _rel(a, b):
    return float(a / b - 1.0) if b else float("nan")


def estimate_row(row) -> dict:
    """One foot's estimate (15 values) as named figures."""
    row = np.asarray(row, float)
    return {"K_N": float(row[F["K_N"]]), "damping": float(row[F["damping"]]), "n": float(row[F["n"]]),
            "law": "nonlinear" if row[F["nonlinear"]] > 0.5 else "linear", "normal_valid": bool(row[F["normal_valid"]] > 0.5),
            "mu": float(row[F["mu"]]), "mu_is_bound": bool(row[F["mu_is_bound"]] > 0.5),
            "sd_K_rel": float(row[F["sd_K_rel"]]), "sd_damping_rel": float(row[F["sd_damping_rel"]]),
            "sd_n": float(row[F["sd_n"]]), "sd_mu": float(row[F["sd_mu"]]), "shear_K": float(row[F["shear_K"]]),
            "usable_mu": float(row[F["usable_mu"]]), "usable_is_bound": bool(row[F["usable_is_bound"]] > 0.5)}


def estimate_error(row, truth: SoilTruth) -> dict:
    """Errors of one foot's estimate (15 values) against `truth`: K_N_rel, damping_rel (fractions),
    n_abs, law_right; mu_abs for a value, or mu_bound_correct (the bound at most the truth + 0.01,
    the force observer's resolution) for a bound. Normal figures are None on a Bekker soil."""
    e = estimate_row(row)
    out = {"soil": truth.name}
    if truth.K_N is not None:
        out["K_N_rel"] = _rel(e["K_N"], truth.K_N)
        out["damping_rel"] = _rel(e["damping"], truth.damping)
        out["n_abs"] = float(abs(e["n"] - truth.n))
        out["law_right"] = (e["law"] == "nonlinear") == truth.nonlinear
    else:
        out.update(K_N_rel=None, damping_rel=None, n_abs=None, law_right=None)
    if e["mu_is_bound"]:
        out.update(mu_is_bound=True, mu_bound=e["mu"], mu_bound_correct=bool(e["mu"] <= truth.mu + 0.01))
    else:
        out.update(mu_is_bound=False, mu_abs=float(abs(e["mu"] - truth.mu)))
    return out


def stance_ends(contact_row) -> np.ndarray:
    """Sample indices of the last stance sample before each lift-off (contact 1 -> 0)."""
    c = np.asarray(contact_row) > 0.5
    return np.flatnonzero(c[:-1] & ~c[1:])


def at_stance_end(times, contact, estimate, k: int, t_from: float) -> list:
    """Per foot, the estimate row (15) at the end of its k-th stance ending after t_from, or None."""
    rows = foot_rows(estimate)
    out = []
    for i in range(len(LEG_NAMES)):
        ends = [j for j in stance_ends(contact[i]) if times[j] > t_from]
        out.append(rows[i, :, ends[k - 1]] if len(ends) >= k else None)
    return out


def feet_regions(contact_state, patch_of) -> np.ndarray:
    """(4, N): the soil region under each foot at each sample (`patch_of(x, y)`: 0 the terrain's)."""
    return np.array([np.asarray(patch_of(*foot_position(contact_state, leg)[:2]), int) for leg in LEG_NAMES])


def reconvergence(times, contact, estimate, contact_state, patch_of, truths, tol: float = 0.1) -> list:
    """Per foot and each region it enters after the first (a soil change under it): the time (s)
    from its first touchdown there until its K_N estimate is within `tol` of that region's truth
    (`truths[k]`) and stays so for the rest of its stances there; nan if it never does, None for a
    Bekker region (no K_N to compare). A list of {leg, region, soil, touchdown, time}."""
    rows = foot_rows(estimate)
    regions = feet_regions(contact_state, patch_of)
    c = np.asarray(contact) > 0.5
    out = []
    for i, leg in enumerate(LEG_NAMES):
        stance_regions = np.where(c[i], regions[i], -1)
        seen = []
        for j in range(len(times)):
            k = stance_regions[j]
            if k < 0 or (seen and seen[-1][0] == k):
                continue
            seen.append((k, j))
        for (k, j0), nxt in zip(seen[1:], seen[2:] + [(None, len(times))]):
            truth = truths[k]
            here = slice(j0, nxt[1])
            if truth.K_N is None:
                out.append({"leg": leg, "region": int(k), "soil": truth.name, "touchdown": float(times[j0]), "time": None})
                continue
            on = c[i, here] & (stance_regions[here] == k)
            ok = np.abs(rows[i, F["K_N"], here] / truth.K_N - 1.0) <= tol
            bad = np.flatnonzero(on & ~ok)
            last_bad = bad[-1] if len(bad) else -1
            later = np.flatnonzero(on[last_bad + 1:])
            time = float(times[j0 + last_bad + 1 + later[0]] - times[j0]) if len(later) else float("nan")
            out.append({"leg": leg, "region": int(k), "soil": truth.name, "touchdown": float(times[j0]), "time": time})
    return out


def region_estimates(times, contact, estimate, contact_state, patch_of, truths) -> list:
    """Per region stood on: the median of the feet's estimates at the ends of their stances in it
    (skipping each foot's first stance there, whose estimate still holds the last soil's), with
    the median's errors against the region's truth."""
    rows = foot_rows(estimate)
    regions = feet_regions(contact_state, patch_of)
    picked = {}
    for i in range(len(LEG_NAMES)):
        last = None
        for j in stance_ends(contact[i]):
            k = int(regions[i, j])
            if k == last:
                picked.setdefault(k, []).append(rows[i, :, j])
            last = k
    out = []
    for k in sorted(picked):
        med = np.median(np.array(picked[k]), axis=0)
        med[F["mu_is_bound"]] = float(np.mean([r[F["mu_is_bound"]] for r in picked[k]]) > 0.5)
        med[F["nonlinear"]] = float(np.mean([r[F["nonlinear"]] for r in picked[k]]) > 0.5)
        out.append({"region": k, "stances": len(picked[k]), "estimate": estimate_row(med),
                    "error": estimate_error(med, truths[k])})
    return out


def walk_summary(times, contact, estimate, contact_state, truths, patch_of=None) -> dict:
    """The walk JSON's figures: `soil_estimate` (per leg, the estimate at the end),
    `soil_estimate_error` (per leg, against the truth of the region its foot is in at the end;
    `truths[k]` region k's, 0 the scenario's terrain), and on a ground map (`patch_of` given)
    `soil_estimate_regions` (region_estimates) and `soil_estimate_reconvergence`."""
    rows = foot_rows(estimate)
    end = len(times) - 1
    where = feet_regions(contact_state, patch_of)[:, end] if patch_of is not None else np.zeros(len(LEG_NAMES), int)
    out = {"soil_estimate": {leg: estimate_row(rows[i, :, end]) for i, leg in enumerate(LEG_NAMES)},
           "soil_estimate_error": {leg: estimate_error(rows[i, :, end], truths[int(where[i])])
                                   for i, leg in enumerate(LEG_NAMES)}}
    if patch_of is not None:
        out["soil_estimate_regions"] = region_estimates(times, contact, estimate, contact_state, patch_of, truths)
        out["soil_estimate_reconvergence"] = reconvergence(times, contact, estimate, contact_state, patch_of, truths)
    return out
