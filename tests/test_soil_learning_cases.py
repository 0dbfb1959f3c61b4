"""The soil-estimation suite's cases (diagrams/experiments/soil_learning.py): the plant step a soil
stiffer than Table I's is run at, and what the estimator learns there."""

import math

import pytest

from locosoil.diagrams.experiments.soil_learning import ResolvingStep, SoilCases


def test_the_resolving_step_keeps_omega_h_at_most_the_reference_s():
    """h_ref / k with k = ceil(sqrt(K / K_ref)): the same soil keeps the step, 4x stiffer halves it,
    10x (sqrt 3.16) takes a quarter; omega_n h = sqrt(K / m) h never exceeds the reference's."""
    K, h = 2.3e7, 5e-4
    assert ResolvingStep(K, K, h) == h
    assert ResolvingStep(4 * K, K, h) == h / 2
    assert ResolvingStep(10 * K, K, h) == h / 4
    assert ResolvingStep(0.1 * K, K, h) == h  # never coarser than the reference
    for scale in (1.5, 2.0, 7.0, 10.0, 99.0):
        k_h = ResolvingStep(scale * K, K, h)
        assert math.sqrt(scale * K) * k_h <= math.sqrt(K) * h * (1 + 1e-12)
        assert math.sqrt(scale * K) * 2 * k_h > math.sqrt(K) * h  # and the largest such h_ref / k


def test_the_suite_runs_the_stiffer_soil_at_both_steps():
    cases = {c.name: c for c in SoilCases()}
    assert cases["stiffer"].time_step is None
    fine = cases["stiffer_at_0.125_ms"]
    assert fine.time_step == pytest.approx(1.25e-4) and fine.soil == cases["stiffer"].soil


@pytest.mark.slow
def test_a_soil_ten_times_gravel_is_learnt_at_the_step_that_resolves_it():
    """Gravel x 10 (K_N 2.3e8 N/m, B_N 4.4e4 N s/m) at 0.125 ms: every target of the issue after
    three stances and at the end (K_N 10 %, damping 30 %, the law eq. 3, mu a correct bound).
    Measured: K_N 0.2 / 0.2 %, damping 3.1 / 4.2 %. At the paper's 0.5 ms the same soil's damper is
    139 / 232 % off: the foot's period on it (0.40 ms) is under the step."""
    from locosoil.diagrams.experiments.soil_learning import RunSoilCase

    r = RunSoilCase({c.name: c for c in SoilCases()}["stiffer_at_0.125_ms"])
    assert r["time_step"] == pytest.approx(1.25e-4)
    assert r["meets_targets"], (r["after_three_stances"], r["at_end"])
