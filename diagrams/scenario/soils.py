"""Which soil a scenario stands on: a catalogue name (Table I's spring-damper, or a Bekker-Wong
terramechanics soil) or a terrain YAML file, with the scenario's `soil` overrides on top.

`soil.model` picks the law: "spring_damper" (the paper's eq. 3 / 4; the default for Table I's
names) or "bekker" (the default for the Bekker catalogue's names). A Bekker soil that is not in
the catalogue (`soil: {model: bekker, n: ..., k_c: ..., k_phi: ..., c: ..., phi: ...}`, on any
terrain name or in a terrain file) needs those five; K_e, R, K_shear and foot_radius default to
SCM's "medium" soil and our 0.05 m pad. A field of the other law is refused, naming the law's
fields.
"""

import dataclasses
from pathlib import Path
from typing import Optional

import yaml
from pydrake.common.yaml import yaml_load_typed

from locosoil.models.soils.bekker import BEKKER_FIELDS, BEKKER_NAMES, BekkerParameters, bekker_terrain
from locosoil.models.errors import ParameterError
from locosoil.models.soils.terrains import TERRAIN_NAMES, SoilParameters, terrain
from locosoil.models.yaml_files import check_yaml_fields, read_yaml_file

SOIL_MODELS = ("spring_damper", "bekker")
SPRING_DAMPER_FIELDS = ("K_N", "B_N", "K_H", "B_H", "law", "n", "friction", "lambda_N", "damping_reference_depth")
BEKKER_REQUIRED = ("n", "k_c", "k_phi", "c", "phi")


@dataclasses.dataclass
class SoilOverrides:
    """Fields that replace the terrain's values; None keeps the terrain's."""

    # The paper's spring-damper (Table I):
    K_N: Optional[float] = None  # N/m^n
    B_N: Optional[float] = None  # N s/m
    K_H: Optional[float] = None  # N/m
    B_H: Optional[float] = None  # N s/m
    law: Optional[str] = None  # "linear" (eq. 3) or "nonlinear" (eq. 4); default linear
    n: Optional[float] = None  # exponent of eq. 4 (default 1), or Bekker's n
    friction: Optional[float] = None  # Coulomb mu; default 0.8
    lambda_N: Optional[float] = None  # N s/m^(n+1), eq. 4; default B_N / d_ref^n
    damping_reference_depth: Optional[float] = None  # m, d_ref; default the standing sinkage
    model: Optional[str] = None  # "spring_damper" (eq. 3 / 4) or "bekker"; default: the terrain's
    # Bekker-Wong / Janosi-Hanamoto (locosoil.models.soils.bekker), SI units:
    k_c: Optional[float] = None  # N/m^(n+1), cohesive modulus
    k_phi: Optional[float] = None  # N/m^(n+2), frictional modulus
    c: Optional[float] = None  # Pa, cohesion
    phi: Optional[float] = None  # deg, internal friction angle
    K_e: Optional[float] = None  # Pa/m, elastic unloading stiffness; default 2e8 (SCM)
    R: Optional[float] = None  # Pa s/m, normal damping; default 3e4 (SCM)
    K_shear: Optional[float] = None  # m, Janosi-Hanamoto K; default 0.01 (SCM)
    foot_radius: Optional[float] = None  # m, the foot pad's radius (Bekker's b); default 0.05


def load_terrain_file(path: str) -> SoilOverrides:
    """A terrain file's soil fields, checked: syntax, unknown fields and types (ParameterError
    naming the file and the line or field)."""
    raw = read_yaml_file(path, "terrain file")
    if not isinstance(raw, dict):
        allowed = ", ".join(f.name for f in dataclasses.fields(SoilOverrides))
        raise ParameterError(f"terrain file {path}: allowed a YAML mapping of soil fields ({allowed})")
    check_yaml_fields(raw, SoilOverrides, label=f"terrain file {path}: ", kind="soil")
    try:
        return yaml_load_typed(schema=SoilOverrides, filename=path)
    except (RuntimeError, ValueError, TypeError, yaml.YAMLError) as e:
        raise ParameterError(f"terrain file {path}: {str(e).splitlines()[0]}") from None


def _refuse_other_law(values: dict, model: str, where: str):
    allowed = BEKKER_FIELDS if model == "bekker" else SPRING_DAMPER_FIELDS
    other = [k for k in (SPRING_DAMPER_FIELDS if model == "bekker" else BEKKER_FIELDS)
             if k not in allowed and values.get(k) is not None]
    if other:
        raise ParameterError(f"{where}soil.{other[0]} does not apply to a {model} soil: allowed model, "
                             + ", ".join(allowed))


def _custom_bekker(name: str, values: dict, where: str) -> BekkerParameters:
    missing = [k for k in BEKKER_REQUIRED if values.get(k) is None]
    if missing:
        raise ParameterError(f"{where}soil.{missing[0]} is missing: allowed a finite value "
                             f"(a bekker soil needs {', '.join(BEKKER_REQUIRED)})")
    return BekkerParameters(name=name, **{k: values[k] for k in BEKKER_FIELDS if values.get(k) is not None})


def ResolveSoil(scenario):
    """The soil of a scenario (SoilParameters for the spring-damper, BekkerParameters for Bekker):
    its terrain (a catalogue name or a YAML file) with its `soil` overrides.

    Raises:
        ParameterError: naming the bad field (an unknown name lists both catalogues).
    """
    overrides = dataclasses.asdict(scenario.soil)
    name, where = scenario.terrain, ""
    if name.endswith((".yaml", ".yml")):
        base = dataclasses.asdict(load_terrain_file(name))
        base.update({k: v for k, v in overrides.items() if v is not None})
        values, where, label = base, f"terrain file {name}: ", Path(name).stem
    elif name in TERRAIN_NAMES or name in BEKKER_NAMES:
        values, label = overrides, name
    else:
        raise ParameterError(f"terrain = {name!r} is unknown: allowed {', '.join(TERRAIN_NAMES)} (spring-damper), "
                             f"{', '.join(BEKKER_NAMES)} (bekker) or a .yaml file")
    model = values.get("model") or ("bekker" if name in BEKKER_NAMES else "spring_damper")
    if model not in SOIL_MODELS:
        raise ParameterError(f"{where}soil.model = {model!r} is unknown: allowed {', '.join(SOIL_MODELS)}")
    _refuse_other_law(values, model, where)
    fields = {k: v for k, v in values.items() if k != "model" and v is not None}
    try:
        if model == "bekker":
            if name in BEKKER_NAMES:
                return bekker_terrain(name, **fields)
            return _custom_bekker(label if where else "custom_bekker", values, where)
        if name in TERRAIN_NAMES:
            return terrain(name, **fields)
        missing = [k for k in ("K_N", "B_N", "K_H", "B_H") if values.get(k) is None]
        if missing:
            raise ParameterError(f"{missing[0]} is missing: allowed a finite value")
        return SoilParameters(name=label, **fields)
    except ParameterError as e:
        if where and not str(e).startswith(where):
            raise ParameterError(f"{where}{e}") from None
        raise


def is_bekker(soil) -> bool:
    return isinstance(soil, BekkerParameters)
