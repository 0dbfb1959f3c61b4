"""The terramechanics soil catalogue: Bekker-Wong pressure-sinkage with Janosi-Hanamoto shear
(bekker_terrains.csv beside this module), by name, beside the paper's Table I (`terrains`).

Per foot, a horizontal circular pad of radius r (Bekker's b = r, area A = pi r^2):
- virgin loading: sigma = (k_c / b + k_phi) z^n, z the sinkage below the undisturbed surface;
- plastic memory (Project Chrono SCM's rule): unloading and reloading are elastic, K_e (Pa/m),
  from the footprint's plastic depth; beyond the stored peak the virgin curve governs again;
  a damping R (Pa s/m) acts on the normal motion;
- shear: tau = (c + sigma tan phi) (1 - exp(-j / K)), j the shear displacement.

Units of the dataclass are SI (N/m^(n+1), N/m^(n+2), Pa, deg, Pa/m, Pa s/m, m); the CSV holds
Wong's kN and kPa. `foot_radius` is our choice (0.05 m, the robot's foot sphere is 0.03 m but a
pad of a few centimetres is what a legged robot on soil carries; Wong's plates are 0.05-0.1 m).
"""

from __future__ import annotations

import csv
import dataclasses
import math
from pathlib import Path

from locosoil.models.errors import ParameterError

BEKKER_CSV = Path(__file__).resolve().parent / "bekker_terrains.csv"
FOOT_RADIUS = 0.05  # m, the default pad radius (Bekker's b)
BEKKER_FIELDS = ("n", "k_c", "k_phi", "c", "phi", "K_e", "R", "K_shear", "foot_radius")


@dataclasses.dataclass(frozen=True)
class BekkerParameters:
    """One terramechanics soil and the foot pad it is pressed by."""

    name: str = "custom"
    n: float = 1.1  # sinkage exponent
    k_c: float = 990.0  # N/m^(n+1), cohesive modulus
    k_phi: float = 1.52843e6  # N/m^(n+2), frictional modulus
    c: float = 1040.0  # Pa, cohesion
    phi: float = 28.0  # deg, internal friction angle
    K_e: float = 2e8  # Pa/m, elastic unloading/reloading stiffness (SCM)
    R: float = 3e4  # Pa s/m, normal damping (SCM)
    K_shear: float = 0.01  # m, Janosi-Hanamoto shear modulus K
    foot_radius: float = FOOT_RADIUS  # m, the pad's radius (Bekker's b)
    source: str = ""

    model = "bekker"  # (a class constant: what `soil.model` names)

    def __post_init__(self):
        validate_bekker(self)

    @property
    def area(self) -> float:
        """A (m^2) of the pad."""
        return math.pi * self.foot_radius**2

    @property
    def k_eq(self) -> float:
        """k_c / b + k_phi (N/m^(n+2)), b = the pad's radius."""
        return self.k_c / self.foot_radius + self.k_phi

    def static_sinkage(self, load: float) -> float:
        """The virgin-curve sinkage (m) under `load` (N): (load / (A (k_c/b + k_phi)))^(1/n)."""
        return (max(load, 0.0) / (self.area * self.k_eq)) ** (1.0 / self.n)

    def traction_coefficient(self, load: float) -> float:
        """tan(phi) + A c / F: the traction limit over the load (N), Coulomb's mu equivalent."""
        return self.traction_limit(load) / load

    def traction_limit(self, load: float) -> float:
        """A c + F tan(phi) (N): the shear force the pad holds under `load` (N)."""
        return self.area * self.c + max(load, 0.0) * math.tan(math.radians(self.phi))


def _check(field: str, value, ok: bool, allowed: str):
    if not ok:
        raise ParameterError(f"soil.{field} = {value!r} is out of range: allowed {allowed}")


def _finite(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def validate_bekker(s: BekkerParameters) -> None:
    """Raises ParameterError naming the first field outside its range."""
    _check("n", s.n, _finite(s.n) and 0.2 <= s.n <= 2.0, "a finite value in [0.2, 2] (Bekker's exponent)")
    _check("k_c", s.k_c, _finite(s.k_c) and s.k_c >= 0, "a finite value >= 0 (N/m^(n+1))")
    _check("k_phi", s.k_phi, _finite(s.k_phi) and s.k_phi >= 0, "a finite value >= 0 (N/m^(n+2))")
    _check("k_phi", s.k_phi, s.k_c + s.k_phi > 0, "k_c + k_phi > 0 (a soil that carries load)")
    _check("c", s.c, _finite(s.c) and s.c >= 0, "a finite value >= 0 (Pa)")
    _check("phi", s.phi, _finite(s.phi) and 0 <= s.phi < 90, "a finite value in [0, 90) (deg)")
    _check("K_e", s.K_e, _finite(s.K_e) and s.K_e > 0, "a finite value > 0 (Pa/m)")
    _check("K_e", s.K_e, s.K_e >= s.k_phi, f"a value >= k_phi = {s.k_phi:g} (SCM's rule: unloading is stiffer than loading)")
    _check("R", s.R, _finite(s.R) and s.R >= 0, "a finite value >= 0 (Pa s/m)")
    _check("K_shear", s.K_shear, _finite(s.K_shear) and s.K_shear > 0, "a finite value > 0 (m)")
    _check("foot_radius", s.foot_radius, _finite(s.foot_radius) and 0.005 <= s.foot_radius <= 0.5,
           "a finite value in [0.005, 0.5] (m)")


def _read_catalogue() -> dict:
    with open(BEKKER_CSV, newline="") as f:
        lines = [line for line in f if not line.startswith("#")]
    return {row["terrain"]: row for row in csv.DictReader(lines)}


_CATALOGUE = _read_catalogue()
BEKKER_NAMES = tuple(_CATALOGUE)


def bekker_row(name: str) -> dict:
    """The raw CSV row (Wong's units) of a Bekker soil."""
    if name not in _CATALOGUE:
        raise ParameterError(f"terrain = {name!r} is unknown: allowed {', '.join(BEKKER_NAMES)}")
    return dict(_CATALOGUE[name])


def bekker_terrain(name: str, **overrides) -> BekkerParameters:
    """The catalogue's soil `name` in SI units, with any field overridden (SI).

    Raises:
        ParameterError: an unknown name (the message lists the valid ones) or a field out of range.
    """
    r = bekker_row(name)
    values = dict(n=float(r["n"]), k_c=1e3 * float(r["k_c_kN"]), k_phi=1e3 * float(r["k_phi_kN"]),
                  c=1e3 * float(r["c_kPa"]), phi=float(r["phi_deg"]), K_e=float(r["K_e"]), R=float(r["R"]),
                  K_shear=float(r["K_shear"]))
    values.update({k: v for k, v in overrides.items() if v is not None})
    return BekkerParameters(name=name, source=r["source"], **values)
