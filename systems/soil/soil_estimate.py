"""The layout of a per-foot soil estimate (SoilEstimator's `soil_estimate` output, the leg MPC's
`soil_estimate` input), and the soil law a controller takes from it.

Per foot, in LEG_NAMES order, fifteen values:
    K_N (N/m^n), damping (N s/m for the linear law, lambda in N s/m^(n+1) for eq. 4), n, nonlinear
    (1: eq. 4's damper lambda d^n d_dot, 0: eq. 3's B_N d_dot), mu (the friction coefficient, or a
    lower bound of it), mu_is_bound (1: the foot never slipped in the window, mu is a lower bound;
    0: a value from slipping samples), normal_valid (1: enough loading data for the normal law),
    sd_K_rel, sd_damping_rel (standard deviations relative to the values), sd_n, sd_mu (absolute),
    shear_K (m, the shear curve's K_j: the slip over which the traction develops; 0 where the foot
    never slid), usable_mu (the largest |f_t| / f_n held within 1 cm of slip from the touchdown
    point) and usable_is_bound (1: no foot slid farther, a lower bound), samples (the effective
    number of samples behind the normal law).
`FromEstimate` turns one foot's row into the SoilLaw a model uses; a foot with no valid estimate
keeps the prior law; the pyramid takes the usable traction where it was measured, else a measured
mu, else (only bounds) the prior's coefficient.
"""

import dataclasses

import numpy as np

from locosoil.models.robots.robot import LEG_NAMES
from locosoil.systems.soil.soil_law import SoilLaw

ESTIMATE_FIELDS = ("K_N", "damping", "n", "nonlinear", "mu", "mu_is_bound", "normal_valid",
                   "sd_K_rel", "sd_damping_rel", "sd_n", "sd_mu", "shear_K", "usable_mu", "usable_is_bound", "samples")
FIELDS_PER_FOOT = len(ESTIMATE_FIELDS)
ESTIMATE_SIZE = FIELDS_PER_FOOT * len(LEG_NAMES)
F = {name: i for i, name in enumerate(ESTIMATE_FIELDS)}


def foot_rows(estimate) -> np.ndarray:
    """The estimate (60, or 60 x N for a log) as (4, 15) or (4, 15, N): [foot, field (, sample)]."""
    e = np.asarray(estimate)
    return e.reshape((len(LEG_NAMES), FIELDS_PER_FOOT) + e.shape[1:])


def estimate_field(estimate, leg: str, field: str):
    """One field of one foot: a scalar of a sample, a row (N) of a log."""
    if leg not in LEG_NAMES:
        raise ValueError(f"leg = {leg!r} is unknown: allowed {', '.join(LEG_NAMES)}")
    if field not in F:
        raise ValueError(f"field = {field!r} is unknown: allowed {', '.join(ESTIMATE_FIELDS)}")
    return np.asarray(estimate)[FIELDS_PER_FOOT * LEG_NAMES.index(leg) + F[field]]


@dataclasses.dataclass(frozen=True)
class EstimateUse:
    """How a controller takes the estimate: the normal law once it is valid; the friction pyramid,
    where the normal law is valid (the foot's forces and sinkage explain each other: under
    `realistic`, where they do not, its noisy ratios made the trot tilt 5 deg and a fetch fall),
    at `friction_margin` of the usable traction where a foot slid past its slip, else of mu where
    a foot slid at its limit (never above the prior's), else the prior's."""

    friction_margin: float = 0.85  # the pyramid's share of a slipping foot's coefficient
    friction_floor: float = 0.1  # the least pyramid coefficient taken from an estimate


def FromEstimate(row, prior: SoilLaw, prior_friction: float, use: EstimateUse = EstimateUse()):
    """(SoilLaw of the normal law, the friction pyramid's coefficient) from one foot's row (15)."""
    row = np.asarray(row, float)
    law = prior
    if row[F["normal_valid"]] > 0.5 and row[F["K_N"]] > 0.0:
        law = dataclasses.replace(prior, K_N=float(row[F["K_N"]]), damping=max(float(row[F["damping"]]), 0.0),
                                  n=float(row[F["n"]]), nonlinear=bool(row[F["nonlinear"]] > 0.5))
    mu = prior_friction
    if row[F["normal_valid"]] < 0.5:  # the forces and the sinkage do not explain each other: no traction
        return law, mu
    measured = (row[F["usable_mu"]] if row[F["usable_is_bound"]] < 0.5 and row[F["usable_mu"]] > 0.0
                else row[F["mu"]] if row[F["mu_is_bound"]] < 0.5 and row[F["mu"]] > 0.0 else None)
    if measured is not None:
        mu = min(prior_friction, max(use.friction_margin * float(measured), use.friction_floor))
    return law, mu
