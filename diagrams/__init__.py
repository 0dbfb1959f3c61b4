"""locosoil.diagrams: wiring and running. Rooms, bottom to top: `scenario` (the typed scenario and
its YAML), `builders` (the station, the closed loops, one case's run), `experiments` (many cases:
reproduce, suites, sweeps, margins), `bench` (what a run costs) and `cli` (the command line).

The public API, one import each (loaded on first use, so that `import locosoil.diagrams` stays
cheap): `from locosoil.diagrams import MakeClosedLoop, Scenario`.
"""

import importlib

_EXPORTS = {
    "scenario.schema": ("Scenario", "LoadScenario", "ValidateScenario", "Push", "StateNoise", "ControllerModel"),
    "scenario.realism": ("Realism", "RealismPreset"),
    "builders.station": ("MakeStation", "StationInfo"),
    "builders.stand": ("BuildStandingLoop", "RunStand"),
    "builders.closed_loop": ("MakeClosedLoop", "RunReach", "SimulateReach", "FixScenarioInputs"),
    "builders.walking": ("MakeWalkingLoop", "RunWalk", "WalkPlan"),
    "builders.fetch": ("PlanFetch", "RunFetch"),
    "builders.push_recovery": ("PushRecoveryRun",),
    "builders.linearization": ("LinearizeStation", "StandingEquilibrium"),
    "builders.replay": ("WriteReplay",),
    "experiments.table_iii": ("TableIIICases", "RandomCases"),
    "experiments.reproduce": ("RunCases", "WriteReport"),
    "experiments.stability": ("TerrainStability",),
}
_WHERE = {name: module for module, names in _EXPORTS.items() for name in names}
__all__ = sorted(_WHERE)


def __getattr__(name):
    if name not in _WHERE:
        raise AttributeError(f"module 'locosoil.diagrams' has no attribute {name!r}")
    return getattr(importlib.import_module(f"locosoil.diagrams.{_WHERE[name]}"), name)
