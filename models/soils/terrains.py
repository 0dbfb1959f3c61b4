"""The terrain catalogue: Table I of the paper (terrains.csv beside this module), by name.

Table I gives, per terrain, the normal and horizontal stiffness and damping of a spring-damper
foot-ground contact: K_N, B_N, K_H, B_H (N/m and N s/m). `SoilParameters` holds one set, plus
the law (eq. 3 linear, eq. 4 nonlinear), the exponent n, the friction coefficient, and the
nonlinear damping constant lambda.

Units of lambda (eq. 4, b(z) = lambda z^n): N s/m^(n+1). Table I's B_N is in N s/m, the damping
of the linear law. Taken literally (lambda = B_N) the nonlinear damper would be ~1e-4 of
critical at these millimetre sinkages. We map B_N to lambda so that the nonlinear damper equals
Table I's B_N at a reference depth d_ref: lambda = B_N / d_ref^n. `damping_reference_depth`
sets d_ref (m); when it is left None, the station uses the static sinkage of one foot under a
quarter of the robot's weight, so that eq. 4 at the standing point has Table I's damping.
Setting `lambda_N` directly overrides the mapping.
"""

from __future__ import annotations

import csv
import dataclasses
import math
from pathlib import Path
from typing import Optional

from locosoil.models.errors import ParameterError

TERRAINS_CSV = Path(__file__).resolve().parent / "terrains.csv"
PAPER_TABLE_III_CSV = Path(__file__).resolve().parent / "paper_table_III.csv"
SOIL_LAWS = ("linear", "nonlinear")
SOFT_TERRAINS = ("gravel", "sand", "compact_clay", "loose_clay")


@dataclasses.dataclass(frozen=True)
class SoilParameters:
    """One terrain's foot-ground contact law."""

    name: str = "custom"  # catalogue name, or "custom"
    K_N: float = 9.1e6  # N/m^n, normal stiffness (Table I; N/m for n = 1)
    B_N: float = 9.0e3  # N s/m, normal damping (Table I)
    K_H: float = 6.9e6  # N/m, horizontal stiffness from the touchdown anchor (Table I)
    B_H: float = 7.9e3  # N s/m, horizontal damping (Table I)
    law: str = "linear"  # "linear" (eq. 3) or "nonlinear" (eq. 4)
    n: float = 1.0  # exponent of the penetration depth (eq. 4); the linear law needs n = 1
    friction: float = 0.8  # Coulomb friction coefficient mu: |f_H| <= mu f_N
    lambda_N: Optional[float] = None  # N s/m^(n+1), eq. 4 damping constant; None: from B_N
    damping_reference_depth: Optional[float] = None  # m, d_ref of lambda = B_N / d_ref^n

    def __post_init__(self):
        validate_soil(self)

    def resolved_lambda(self, reference_depth: float) -> float:
        """lambda (N s/m^(n+1)) of eq. 4: `lambda_N`, else B_N / d_ref^n."""
        if self.lambda_N is not None:
            return float(self.lambda_N)
        d_ref = self.damping_reference_depth or reference_depth
        return self.B_N / d_ref**self.n

    def static_sinkage(self, load: float) -> float:
        """Depth (m) at which the spring alone carries `load` (N): (load / K_N)^(1/n)."""
        return (load / self.K_N) ** (1.0 / self.n)


def _check(field: str, value, ok: bool, allowed: str):
    if not ok:
        raise ParameterError(f"soil.{field} = {value!r} is out of range: allowed {allowed}")


def _finite(x) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x)


def validate_soil(s: SoilParameters) -> None:
    """Raises ParameterError naming the first field outside its range."""
    for field in ("K_N", "K_H"):
        v = getattr(s, field)
        _check(field, v, _finite(v) and v > 0, "a finite value > 0 (N/m)")
    for field in ("B_N", "B_H"):
        v = getattr(s, field)
        _check(field, v, _finite(v) and v >= 0, "a finite value >= 0 (N s/m)")
    _check("law", s.law, s.law in SOIL_LAWS, f"one of {', '.join(SOIL_LAWS)}")
    _check("n", s.n, _finite(s.n) and s.n > 0, "a finite value > 0")
    if s.law == "linear":
        _check("n", s.n, s.n == 1.0, "1 for the linear law (eq. 3); use law: nonlinear")
    _check("friction", s.friction, _finite(s.friction) and s.friction >= 0, "a finite value >= 0")
    if s.lambda_N is not None:
        _check("lambda_N", s.lambda_N, _finite(s.lambda_N) and s.lambda_N >= 0,
               "a finite value >= 0 (N s/m^(n+1))")
    if s.damping_reference_depth is not None:
        d = s.damping_reference_depth
        _check("damping_reference_depth", d, _finite(d) and d > 0, "a finite value > 0 (m)")


def _read_catalogue() -> dict:
    rows = {}
    with open(TERRAINS_CSV, newline="") as f:
        lines = [line for line in f if not line.startswith("#")]
    for row in csv.DictReader(lines):
        rows[row["terrain"]] = row
    return rows


_CATALOGUE = _read_catalogue()
TERRAIN_NAMES = tuple(_CATALOGUE)


def terrain_row(name: str) -> dict:
    """The raw Table I row of a terrain (Young's modulus range included)."""
    if name not in _CATALOGUE:
        raise ParameterError(f"terrain = {name!r} is unknown: allowed {', '.join(TERRAIN_NAMES)}")
    return dict(_CATALOGUE[name])


def terrain(name: str, **overrides) -> SoilParameters:
    """Table I's parameters of terrain `name`, with any field overridden.

    Raises:
        ParameterError: unknown name (the message lists the valid ones) or a field out of range.
    """
    row = terrain_row(name)
    values = {k: float(row[k]) for k in ("K_N", "B_N", "K_H", "B_H")}
    values.update({k: v for k, v in overrides.items() if v is not None})
    return SoilParameters(name=name, **values)


@dataclasses.dataclass(frozen=True)
class PaperCase:
    """One row of the paper's Table III (m, world frame)."""

    terrain: str
    case: int
    target: tuple
    ee: tuple  # the paper's final end-effector position
    error: tuple  # the paper's absolute steady-state error per axis


def PaperTableIII() -> list:
    """The 12 rows of Table III (paper_table_III.csv beside this module), in file order."""
    with open(PAPER_TABLE_III_CSV, newline="") as f:
        lines = [line for line in f if not line.startswith("#")]
    out = []
    for r in csv.DictReader(lines):
        v = lambda *k: tuple(float(r[x]) for x in k)  # noqa: E731
        out.append(PaperCase(r["terrain"], int(r["case"]), v("target_x", "target_y", "target_z"),
                             v("ee_x", "ee_y", "ee_z"), v("err_x", "err_y", "err_z")))
    return out
