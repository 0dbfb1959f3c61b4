"""The soil law of Section II-B: the three conditions, friction, anchor, parameter checks."""

import math

import pytest

from locosoil.models.errors import ParameterError

from locosoil.models.soils.terrains import SoilParameters, terrain, TERRAIN_NAMES
from locosoil.systems.soil.soil_law import (
    SoilLaw,
    explicit_step_bound,
    horizontal_force,
    normal_force,
    normal_force_derivatives,
)

SAND = terrain("sand")
LINEAR = SoilLaw.FromParameters(SAND, reference_depth=2e-5)
NONLINEAR = SoilLaw.FromParameters(terrain("sand", law="nonlinear", n=1.3), reference_depth=2e-5)
LAWS = [LINEAR, NONLINEAR]


@pytest.mark.parametrize("law", LAWS)
def test_no_force_out_of_contact(law):
    for d in (0.0, -1e-6, -0.1):
        for d_dot in (-1.0, 0.0, 1.0):
            assert normal_force(law, d, d_dot) == 0.0


@pytest.mark.parametrize("law", LAWS)
def test_penetrating_spring_and_damper_both_push_up(law):
    d, d_dot = 1e-4, 0.05
    spring = law.K_N * d**law.n
    b = law.damping * d**law.n if law.nonlinear else law.damping
    assert normal_force(law, d, d_dot) == pytest.approx(spring + b * d_dot, rel=1e-14)
    assert normal_force(law, d, d_dot) > normal_force(law, d, 0.0) > 0.0


@pytest.mark.parametrize("law", LAWS)
def test_withdrawing_spring_only_and_never_pulls(law):
    d = 1e-4
    assert normal_force(law, d, -0.05) == pytest.approx(law.K_N * d**law.n, rel=1e-14)
    assert normal_force(law, d, -1e3) >= 0.0


def test_linear_law_is_eq_3():
    assert normal_force(LINEAR, 2e-5, 0.01) == pytest.approx(9.1e6 * 2e-5 + 9e3 * 0.01, rel=1e-14)


@pytest.mark.parametrize("law", LAWS)
def test_damping_opposes_penetration_rate(law):
    d = 5e-5
    assert normal_force(law, d, 0.01) - normal_force(law, d, 0.0) > 0.0


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("d, d_dot", [(1e-4, 0.02), (3e-5, -0.01), (2e-6, 0.5)])
def test_derivatives_against_finite_differences(law, d, d_dot):
    k, b = normal_force_derivatives(law, d, d_dot)
    eps_d, eps_v = 1e-3 * d, 1e-6
    k_fd = (normal_force(law, d + eps_d, d_dot) - normal_force(law, d - eps_d, d_dot)) / (2 * eps_d)
    b_fd = (normal_force(law, d, d_dot + eps_v) - normal_force(law, d, d_dot - eps_v)) / (2 * eps_v)
    assert k == pytest.approx(k_fd, rel=1e-5)
    assert b == pytest.approx(b_fd, rel=1e-5, abs=1e-9)


def test_horizontal_spring_damper_inside_the_cone():
    fz = 200.0
    fx, fy, slip = horizontal_force(LINEAR, fz, 1e-6, -2e-6, 0.0, 0.0)
    assert not slip
    assert (fx, fy) == pytest.approx((-LINEAR.K_H * 1e-6, LINEAR.K_H * 2e-6), rel=1e-14)


def test_horizontal_force_capped_by_friction():
    fz = 200.0
    fx, fy, slip = horizontal_force(LINEAR, fz, 1e-3, 1e-3, 0.1, 0.0)
    assert slip
    assert math.hypot(fx, fy) == pytest.approx(LINEAR.mu * fz, rel=1e-12)
    assert fx < 0 and fy < 0  # opposes the displacement
    assert horizontal_force(LINEAR, 0.0, 1e-3, 0.0, 0.0, 0.0)[:2] == (0.0, 0.0)


def test_explicit_bound_closed_form():
    law = SoilLaw(K_N=1e6, damping=0.0, n=1.0, nonlinear=False, K_H=1e6, B_H=0.0, mu=1.0)
    # Undamped: K h^2 / m = 4  ->  h = 2 sqrt(m / K).
    assert explicit_step_bound(law, 1.0) == pytest.approx(2e-3, rel=1e-12)


@pytest.mark.parametrize(
    "field, value",
    [("K_N", -1.0), ("K_N", float("inf")), ("K_H", 0.0), ("B_N", -1.0), ("B_H", float("nan")),
     ("n", 0.0), ("n", -1.0), ("friction", -0.1), ("lambda_N", -1.0), ("law", "cubic")],
)
def test_bad_parameters_name_the_field(field, value):
    kwargs = {"law": "nonlinear"} if field in ("n", "lambda_N") else {}
    kwargs[field] = value
    with pytest.raises(ParameterError, match=rf"soil\.{field} = .* allowed"):
        SoilParameters(**kwargs)


def test_catalogue_has_table_I():
    assert TERRAIN_NAMES == ("concrete", "gravel", "sand", "compact_clay", "loose_clay")
    assert terrain("loose_clay").K_N == 3.4e5 and terrain("gravel").B_H == 1.2e4
    with pytest.raises(ParameterError, match="allowed concrete, gravel"):
        terrain("mud")


def test_lambda_mapping_matches_B_N_at_the_reference_depth():
    s = terrain("sand", law="nonlinear", n=1.2)
    d_ref = 2e-5
    lam = s.resolved_lambda(d_ref)
    assert lam * d_ref**1.2 == pytest.approx(s.B_N, rel=1e-12)
