"""Typed scenarios, loaded with Drake's `yaml_load_typed` (the hardware_sim idiom).

A scenario file holds several named scenarios; `LoadScenario(filename=..., scenario_name=...,
scenario_text=...)` reads one, applies inline YAML overrides on top and checks every field.
Every field has a default, so `Scenario()` is the built-in default.
"""


import dataclasses
import math
from pathlib import Path
from typing import Optional

from pydrake.common.yaml import yaml_load_typed

from locosoil.models.terrains import (
    TERRAIN_NAMES,
    ParameterError,
    SoilParameters,
    terrain,
)

SCENARIOS_DIR = Path(__file__).resolve().parent / "scenarios"
PAPER_TIME_STEP = 5e-4  # s, Table II simulation sampling time


@dataclasses.dataclass
class SoilOverrides:
    """Fields that replace the terrain's Table I values; None keeps the terrain's."""

    K_N: Optional[float] = None  # N/m^n
    B_N: Optional[float] = None  # N s/m
    K_H: Optional[float] = None  # N/m
    B_H: Optional[float] = None  # N s/m
    law: Optional[str] = None  # "linear" (eq. 3) or "nonlinear" (eq. 4); default linear
    n: Optional[float] = None  # exponent of eq. 4; default 1
    friction: Optional[float] = None  # Coulomb mu; default 0.8
    lambda_N: Optional[float] = None  # N s/m^(n+1), eq. 4; default B_N / d_ref^n
    damping_reference_depth: Optional[float] = None  # m, d_ref; default the standing sinkage


@dataclasses.dataclass
class Scenario:
    """One simulation case. Units SI; the world frame has z up, origin on the undeformed ground."""

    terrain: str = "sand"  # a Table I name, or a YAML file with SoilOverrides fields
    soil: SoilOverrides = dataclasses.field(default_factory=SoilOverrides)  # overrides
    soil_scheme: str = "implicit"  # "implicit" (backward-Euler soil) or "explicit"
    time_step: Optional[float] = None  # s; None: 0.5 ms (paper), or the explicit bound if lower
    duration: float = 2.0  # s of simulated time
    initial_trunk_xyz: Optional[list[float]] = None  # m, p_WB at t = 0; None: feet on z = 0
    target: Optional[list[float]] = None  # m, p_W of the end-effector target (reach runs)
    random_seed: int = 0  # seed of every random draw in the run
    visualize: bool = False  # record a Meshcat replay


def _load_terrain_file(path: str) -> SoilOverrides:
    return yaml_load_typed(schema=SoilOverrides, filename=path)


def ResolveSoil(scenario: Scenario) -> SoilParameters:
    """The SoilParameters of a scenario: its terrain (catalogue name or YAML file) with its
    `soil` overrides. Raises ParameterError naming the bad field."""
    overrides = dataclasses.asdict(scenario.soil)
    name = scenario.terrain
    if name in TERRAIN_NAMES:
        return terrain(name, **overrides)
    if name.endswith((".yaml", ".yml")) and Path(name).is_file():
        base = dataclasses.asdict(_load_terrain_file(name))
        missing = [k for k in ("K_N", "B_N", "K_H", "B_H") if base[k] is None and overrides[k] is None]
        if missing:
            raise ParameterError(f"terrain file {name}: soil.{missing[0]} is missing: allowed a finite value")
        base.update({k: v for k, v in overrides.items() if v is not None})
        return SoilParameters(name=Path(name).stem, **{k: v for k, v in base.items() if v is not None})
    raise ParameterError(
        f"terrain = {name!r} is unknown: allowed {', '.join(TERRAIN_NAMES)} or a .yaml file"
    )


def ValidateScenario(s: Scenario) -> None:
    """Raises ParameterError naming the first field outside its range."""
    ResolveSoil(s)
    if s.soil_scheme not in ("implicit", "explicit"):
        raise ParameterError(f"soil_scheme = {s.soil_scheme!r} is unknown: allowed implicit, explicit")
    if s.time_step is not None and not (math.isfinite(s.time_step) and 0 < s.time_step <= 0.01):
        raise ParameterError(f"time_step = {s.time_step!r} is out of range: allowed (0, 0.01] s")
    if not (math.isfinite(s.duration) and s.duration > 0):
        raise ParameterError(f"duration = {s.duration!r} is out of range: allowed a finite value > 0 (s)")
    for field in ("initial_trunk_xyz", "target"):
        v = getattr(s, field)
        if v is not None and (len(v) != 3 or not all(math.isfinite(x) for x in v)):
            raise ParameterError(f"{field} = {v!r} is out of range: allowed 3 finite numbers (m)")


def LoadScenario(
    filename: Optional[str] = None,
    scenario_name: Optional[str] = None,
    scenario_text: str = "{}",
    defaults: Optional[Scenario] = None,
) -> Scenario:
    """Reads a scenario: `defaults`, then the named one from `filename`, then `scenario_text`.

    Args:
        filename: a YAML file of named scenarios (a mapping name -> Scenario fields), or None.
        scenario_name: which one; required with `filename`.
        scenario_text: inline YAML overrides, e.g. "{terrain: gravel, duration: 3}".
        defaults: the starting point (default Scenario()); it is not mutated.

    Raises:
        ParameterError: a field out of range, or a YAML field that does not parse.
    """
    result = dataclasses.replace(defaults) if defaults is not None else Scenario()
    try:
        if filename is not None:
            result = yaml_load_typed(
                schema=Scenario, filename=filename, child_name=scenario_name, defaults=result
            )
        result = yaml_load_typed(schema=Scenario, data=scenario_text, defaults=result)
    except (RuntimeError, ValueError, TypeError) as e:
        raise ParameterError(f"scenario YAML: {str(e).splitlines()[0]}") from None
    ValidateScenario(result)
    return result
