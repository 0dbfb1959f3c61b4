"""The walking benchmark's cases are the locomotion issue's, and its table reports each figure."""

from locosoil.diagrams.experiments.walk_matrix import SOFTER, WalkCases, WalkMatrixTable
from locosoil.models.soils.terrains import SOFT_TERRAINS


def test_the_cases_are_the_issues():
    cases = {c.name: c for c in WalkCases()}
    for gait, speed in (("trot", 0.5), ("pace", 0.3), ("walk", 0.15)):
        for t in SOFT_TERRAINS:
            c = cases[f"{gait}_{t}"]
            assert (c.gait, c.terrain, c.speed, c.distance, c.soil_scale) == (gait, t, speed, 5.0, 1.0)
        assert all(cases[f"trot1_{t}"].speed == 1.0 for t in SOFT_TERRAINS)  # the stretch
    assert cases["turn_sand"].yaw_rate == 0.3 and cases["sidestep_sand"].lateral == 0.2
    softer = cases["trot_loose_clay_softer"]
    assert softer.terrain == "loose_clay" and softer.soil_scale == 1.0 / SOFTER == 0.1


def test_the_table_has_a_row_per_case_with_its_figures_and_errors():
    row = {"case": "trot_sand", "terrain": "sand", "soil_scale": 1.0, "command": {"speed": 0.5, "lateral": 0.0,
                                                                                  "yaw_rate": 0.0},
           "distance_travelled": 5.0, "mean_speed": 0.499, "speed_error": -0.002, "heading_error_deg": 0.01,
           "trunk_tilt_max_deg": 0.6, "trunk_height_rms_error": 0.0016, "foot_slip_max": 0.002, "sinkage_max": 7e-4,
           "touchdown_timing_error_ms": {"p50": 20.0, "p99": 25.0}, "mpc_solve_ms_p50": 9.9, "mpc_solve_ms_p99": 78.6,
           "realtime_factor": 0.54, "meets_targets": True, "fell": False}
    table = WalkMatrixTable([row, {"case": "pace_sand", "error": "RuntimeError: boom"}])
    lines = table.splitlines()
    assert len(lines) == 4 and lines[0].count("|") == lines[2].count("|") == 16
    assert "| trot_sand | sand | 0.5, 0; 0 | 5.00 | 0.499 | -0.2 % | +0.01 | 0.60 | 1.6 | 2.0 | 0.7 | 20/25 | 9.9/78.6 | 0.54 | yes |" \
        == lines[2]
    assert "ERROR RuntimeError: boom" in lines[3]
