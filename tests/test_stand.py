"""The PD standing baseline on every terrain: no blow-up, sinkage = load / K_N, no tilt."""

import pytest

from locosoil.diagrams.scenario import Scenario
from locosoil.diagrams.stand import RunStand
from locosoil.models.terrains import SOFT_TERRAINS


@pytest.fixture(scope="module")
def stands():
    return {t: RunStand(Scenario(terrain=t, duration=2.0)) for t in SOFT_TERRAINS + ("concrete",)}


@pytest.mark.parametrize("terrain", SOFT_TERRAINS + ("concrete",))
def test_standing_is_stable_at_the_paper_step(stands, terrain):
    r = stands[terrain]
    assert r.finite
    assert r.time_step == 5e-4
    assert r.scheme == "implicit"
    assert r.trunk_tilt_max_deg < 0.5


@pytest.mark.parametrize("terrain", SOFT_TERRAINS + ("concrete",))
def test_static_sinkage_is_load_over_stiffness(stands, terrain):
    r = stands[terrain]
    total = sum(r.foot_load.values())
    # The feet carry the robot's weight (75 kg x 9.81 m/s^2), to 0.1 %: the run has settled.
    assert total == pytest.approx(75.0 * 9.81, rel=1e-3)
    for leg, d in r.sinkage.items():
        # 2 %: the tolerance; the backward-Euler soil is exact at rest, so this is loose.
        assert d == pytest.approx(r.sinkage_analytic[leg], rel=0.02), leg


def test_explicit_scheme_agrees_at_its_own_step():
    implicit = RunStand(Scenario(terrain="compact_clay", duration=0.6))
    explicit = RunStand(Scenario(terrain="compact_clay", duration=0.6, soil_scheme="explicit"))
    assert explicit.time_step < 0.5 * 4.4e-4  # chosen well below the bound
    for leg in implicit.sinkage:
        assert explicit.sinkage[leg] == pytest.approx(implicit.sinkage[leg], rel=1e-3)
