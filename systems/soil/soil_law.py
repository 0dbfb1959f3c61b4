"""The paper's soil law (Section II-B) as pure functions of plain floats (or AutoDiffXd).

Per foot, with d = -p_WF_z the penetration (m, ground plane z = 0) and d_dot its rate:
- out of contact (d <= 0): no force in any direction;
- normal (up): f_z = K_N d + B_N d_dot (eq. 3, linear) or f_z = K_N d^n + lambda d^n d_dot
  (eq. 4, nonlinear); the damper acts only while penetrating (d_dot > 0); withdrawing, the
  spring alone acts until the foot is out; the ground never pulls (f_z >= 0);
- horizontal: f_H = -K_H (p_WF_xy - a_xy) - B_H v_WF_xy from the anchor a where the foot
  touched down, capped by Coulomb friction |f_H| <= mu f_z.

Both the plant-side SoilContactForce and the controllers' models (LegForceMpc, the stability
analysis) import this module; it imports nothing of locosoil's but the terrain catalogue.
"""

import dataclasses
import math

from locosoil.models.soils.terrains import SoilParameters


@dataclasses.dataclass(frozen=True)
class SoilLaw:
    """The law's constants, resolved to plain floats (see locosoil.models.soils.terrains)."""

    K_N: float  # N/m^n
    damping: float  # N s/m (linear, B_N) or N s/m^(n+1) (nonlinear, lambda)
    n: float  # exponent of d
    nonlinear: bool  # eq. 4 if True, eq. 3 if False
    K_H: float  # N/m
    B_H: float  # N s/m
    mu: float  # friction coefficient

    @staticmethod
    def FromParameters(soil: SoilParameters, reference_depth: float) -> "SoilLaw":
        nonlinear = soil.law == "nonlinear"
        damping = soil.resolved_lambda(reference_depth) if nonlinear else soil.B_N
        return SoilLaw(soil.K_N, damping, soil.n, nonlinear, soil.K_H, soil.B_H, soil.friction)


def normal_force(law: SoilLaw, d: float, d_dot: float, loading=None) -> float:
    """f_z (N, up) at penetration d (m) and rate d_dot (m/s): eq. 3 / eq. 4 with the paper's
    three conditions. `loading` picks the branch (the damper acts, or spring only); None: by the
    sign of d_dot (the implicit step picks the branch where the step ends)."""
    if d <= 0.0:
        return 0.0
    dn = d if law.n == 1.0 else d**law.n
    spring = law.K_N * dn
    if not (d_dot > 0.0 if loading is None else loading):  # withdrawing: spring only
        return spring
    b = law.damping * dn if law.nonlinear else law.damping
    return spring + b * d_dot  # >= 0 on the loading branch by d_dot; a forced branch may have d_dot < 0


def normal_force_derivatives(law: SoilLaw, d: float, d_dot: float, loading=None) -> tuple:
    """(df_z/dd, df_z/dd_dot) of `normal_force` (same `loading`), for d > 0. n < 1 is evaluated at
    d >= 1 um."""
    dd = max(d, 1e-6)
    if law.n == 1.0:
        dn, ddn = d, 1.0
    else:
        dn, ddn = d**law.n, law.n * dd ** (law.n - 1.0)
    k = law.K_N * ddn
    if not (d_dot > 0.0 if loading is None else loading):
        return k, 0.0
    if law.nonlinear:
        return k + law.damping * ddn * d_dot, law.damping * dn
    return k, law.damping


def horizontal_force(law: SoilLaw, f_z: float, dx: float, dy: float, vx: float, vy: float):
    """(f_x, f_y, slipping) from the anchor offset (dx, dy) = p - a (m) and velocity (m/s),
    capped at mu f_z."""
    fx = -law.K_H * dx - law.B_H * vx
    fy = -law.K_H * dy - law.B_H * vy
    return cap_friction(law.mu * f_z, fx, fy)


def cap_friction(cap: float, fx: float, fy: float, always: bool = False):
    """(f_x, f_y, slipping): the horizontal force scaled onto the friction circle of radius cap
    (`always`: also from inside it, a foot the solve slid on the cone). (Compares squares first,
    so it also runs on AutoDiffXd without a sqrt at zero.)"""
    n2 = fx * fx + fy * fy
    if n2 <= cap * cap and not always:
        return fx, fy, False
    s = cap / n2**0.5 if n2 > 0.0 else 0.0 * fx
    return fx * s, fy * s, True


def explicit_step_bound(law: SoilLaw, effective_mass: float) -> float:
    """Largest h (s) for which the explicit spring-damper on `effective_mass` (kg) is stable:
    K h^2 / m + 2 B h / m < 4, for the normal and the horizontal pair, whichever is smaller."""
    out = math.inf
    for K, B in ((law.K_N, law.damping if not law.nonlinear else 0.0), (law.K_H, law.B_H)):
        # K h^2 + 2 B h - 4 m = 0
        h = (-2.0 * B + math.sqrt(4.0 * B * B + 16.0 * K * effective_mass)) / (2.0 * K)
        out = min(out, h)
    return out
