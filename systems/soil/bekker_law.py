"""The Bekker-Wong / Janosi-Hanamoto foot-soil law with plastic footprints, as pure functions
of plain floats: the reference that the compiled kernel (`bekker_kernel`) is tested against.

Per foot pad (radius r, area A), z = -p_WF_z the sinkage below the undisturbed surface (m), z_p
the plastic depth of the footprint it presses (m; 0 on virgin soil):
- pressure: sigma = max(0, min(k z^n, K_e (z - z_p))), k = k_c / r + k_phi. The elastic line
  K_e (z - z_p) starts at the footprint's floor; where it would exceed the virgin (yield) curve
  the virgin curve governs and the soil yields (SCM's rule): z_p <- z - k z^n / K_e, so the
  elastic line meets the virgin curve at the new peak. Unloading and reloading are elastic up to
  the peak, then virgin again. The peak pressure stored with the footprint is K_e (z_peak - z_p).
- normal force: f_z = A (sigma + R z_dot) while the pad touches the footprint's floor (z > z_p),
  never pulling (f_z >= 0); the damper acts in both directions (SCM's, not capped by the yield).
- shear (Janosi-Hanamoto): |f_H| = T (1 - exp(-|j| / K)), T = A c + f_z tan(phi), opposing the
  shear displacement j = p_WF_xy - a_xy from the point a where the pad touched down; plus a
  damping A R on the horizontal velocity (our choice; SCM has none, a pad on a leg chatters
  without it), the sum capped at T, the traction limit that replaces Coulomb's mu f_z. When |j|
  exceeds J_SLIP_FACTOR K (99.3 % of T) the soil has failed in shear: the anchor a follows the
  pad so that |j| stays there, and the slip accumulates.
"""

import dataclasses
import math

from locosoil.models.soils.bekker import BekkerParameters

J_SLIP_FACTOR = 5.0  # |j| / K beyond which the shear is plastic (the anchor follows the pad)


@dataclasses.dataclass(frozen=True)
class BekkerLaw:
    """The law's constants, resolved to plain floats (SI)."""

    k: float  # N/m^(n+2), k_c / r + k_phi
    n: float
    K_e: float  # Pa/m
    R: float  # Pa s/m
    c: float  # Pa
    tan_phi: float
    K_shear: float  # m
    radius: float  # m
    area: float  # m^2

    @staticmethod
    def FromParameters(s: BekkerParameters) -> "BekkerLaw":
        return BekkerLaw(s.k_eq, s.n, s.K_e, s.R, s.c, math.tan(math.radians(s.phi)), s.K_shear,
                         s.foot_radius, s.area)

    def as_vector(self) -> list:
        """[k, n, K_e, R, c, tan_phi, K_shear, radius, area]: the kernel's `law` argument."""
        return [self.k, self.n, self.K_e, self.R, self.c, self.tan_phi, self.K_shear, self.radius, self.area]


def virgin_pressure(law: BekkerLaw, z: float) -> float:
    """k z^n (Pa) at sinkage z (m); 0 above the surface."""
    return law.k * z**law.n if z > 0.0 else 0.0


def pressure(law: BekkerLaw, z: float, z_p: float) -> float:
    """sigma (Pa) at sinkage z in a footprint of plastic depth z_p: the elastic line from the
    footprint's floor, capped by the virgin curve."""
    if z <= z_p:
        return 0.0
    return min(virgin_pressure(law, z), law.K_e * (z - z_p))


def plastic_depth_after(law: BekkerLaw, z: float, z_p: float) -> float:
    """The footprint's plastic depth after the pad reached z: deeper where the virgin curve
    governs (the soil yielded), unchanged on the elastic branch."""
    if z <= 0.0:
        return z_p
    return max(z_p, z - virgin_pressure(law, z) / law.K_e)


def normal_force(law: BekkerLaw, z: float, z_dot: float, z_p: float) -> float:
    """f_z (N, up) at sinkage z (m), rate z_dot (m/s, positive sinking), plastic depth z_p."""
    if z <= z_p:
        return 0.0
    return max(0.0, law.area * (pressure(law, z, z_p) + law.R * z_dot))


def janosi_factor(j: float, K: float) -> float:
    """(1 - exp(-j / K)) / j (1/m) for j >= 0, its limit 1 / K at j = 0 (no 0/0)."""
    x = j / K
    if x < 1e-6:
        return (1.0 - 0.5 * x) / K
    return -math.expm1(-x) / j


def shear_force(law: BekkerLaw, f_z: float, jx: float, jy: float, vx: float = 0.0, vy: float = 0.0):
    """(f_x, f_y, slipping): Janosi-Hanamoto on the shear displacement (jx, jy) (m) plus the
    pad's horizontal damping, capped at the traction limit A c + f_z tan(phi)."""
    T = traction_limit(law, f_z)
    s = T * janosi_factor(math.hypot(jx, jy), law.K_shear)
    b = law.area * law.R
    fx, fy = -s * jx - b * vx, -s * jy - b * vy
    n2 = fx * fx + fy * fy
    if n2 <= T * T:
        return fx, fy, math.hypot(jx, jy) > J_SLIP_FACTOR * law.K_shear
    scale = T / math.sqrt(n2)
    return fx * scale, fy * scale, True


def traction_limit(law: BekkerLaw, f_z: float) -> float:
    """A c + f_z tan(phi) (N)."""
    return law.area * law.c + max(f_z, 0.0) * law.tan_phi


def static_sinkage(law: BekkerLaw, load: float) -> float:
    """Closed form (m): z = (F / (A k))^(1/n), the virgin curve under a quasi-static load F (N)."""
    return (max(load, 0.0) / (law.area * law.k)) ** (1.0 / law.n)


def elastic_stiffness(law: BekkerLaw) -> float:
    """A K_e (N/m): the stiffest normal branch (unloading, reloading)."""
    return law.area * law.K_e


def explicit_step_bound(law: BekkerLaw, effective_mass: float) -> float:
    """Largest h (s) for which the explicit law on `effective_mass` (kg) is stable on its stiffest
    branch: K h^2 / m + 2 B h / m < 4 with K = A K_e, B = A R (the virgin branch and the shear are
    softer)."""
    K, B = elastic_stiffness(law), law.area * law.R
    return (-2.0 * B + math.sqrt(4.0 * B * B + 16.0 * K * effective_mass)) / (2.0 * K)

