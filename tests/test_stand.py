"""The PD standing baseline on every terrain: no blow-up, sinkage = load / K_N, no tilt."""

import pytest

from locosoil.diagrams.scenario.schema import Scenario
from locosoil.diagrams.builders.stand import RunStand
from locosoil.models.robots.robot import RobotGeometry
from locosoil.models.soils.terrains import SOFT_TERRAINS
from locosoil.models.soils.terrains import terrain as terrain_params

ROBOT_MASS = 75.0  # kg, Table II's total (tests/test_robot_model.py checks the URDF's sum)


DROP = 0.02  # m: the robot starts with its feet this far above the surface and falls onto it


@pytest.fixture(scope="module")
def stands():
    """Each terrain's standing run, the robot dropped from DROP above the surface (not put down
    at the closed form), 2.5 s: it lands, bounces on the soil and settles under the PD."""
    z0 = RobotGeometry().stand_height + DROP
    return {t: RunStand(Scenario(terrain=t, duration=2.5, initial_trunk_xyz=[0.0, 0.0, z0]))
            for t in SOFT_TERRAINS + ("concrete",)}


@pytest.mark.parametrize("terrain", SOFT_TERRAINS + ("concrete",))
def test_standing_is_stable_at_the_paper_step(stands, terrain):
    r = stands[terrain]
    assert r.finite
    assert r.time_step == 5e-4
    assert r.scheme == "implicit"
    assert r.trunk_tilt_max_deg < 0.5


@pytest.mark.parametrize("terrain", SOFT_TERRAINS + ("concrete",))
def test_a_dropped_robot_settles_at_the_static_sinkage_of_its_weight(stands, terrain):
    """Closed form independent of the run's own forces: with the linear law (Table I, n = 1) the
    four springs at rest carry the weight, so sum_i d_i = m g / K_N whatever the load's split
    (m: the plant's total mass, not a measured force). Then each foot at its own load."""
    r = stands[terrain]
    law = terrain_params(terrain)
    assert law.n == 1.0
    weight = ROBOT_MASS * 9.81  # N
    # Measured after the drop, relative: loads against the weight 3e-6 to 2.5e-5 (loose clay),
    # the mean sinkage against m g / (4 K_N) 3e-6 to 1.1e-5, each foot against its own load
    # 3e-6 to 1.8e-5; on concrete (54 nm of sinkage) the last two are 2.1e-4 and 2.5e-4. Bounds
    # about 4x the worst: 1e-4 on the soft soils, 1e-3 on concrete (the PD's last oscillation
    # over the 5 ms-sampled window). The per-foot bound was 2 %, the issue's.
    rel = 1e-3 if terrain == "concrete" else 1e-4
    assert sum(r.foot_load.values()) == pytest.approx(weight, rel=1e-4)
    mean_sinkage = sum(r.sinkage.values()) / 4.0
    assert mean_sinkage == pytest.approx(weight / (4.0 * law.K_N), rel=rel)
    for leg, d in r.sinkage.items():
        assert d == pytest.approx(r.sinkage_analytic[leg], rel=rel), leg
        assert d > 0.0


def test_explicit_scheme_agrees_at_its_own_step():
    implicit = RunStand(Scenario(terrain="compact_clay", duration=0.6))
    explicit = RunStand(Scenario(terrain="compact_clay", duration=0.6, soil_scheme="explicit"))
    assert explicit.time_step < 0.5 * 4.4e-4  # chosen well below the bound
    for leg in implicit.sinkage:
        assert explicit.sinkage[leg] == pytest.approx(implicit.sinkage[leg], rel=1e-3)
