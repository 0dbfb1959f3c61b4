"""`locosoil bench`: it runs briefly, its JSON has the fields, and its figures agree with what
they must be whatever the machine (a closed loop does more than the plant alone, two workers do
at most twice one's work, percentiles are ordered). No speed target is asserted: the figures are
the benchmark's output, not a test's pass condition."""

import importlib.util
import json
import math
import os

import pytest

from locosoil.diagrams.cli.main import main


def test_bench_runs_and_writes_its_fields(tmp_path, capsys, example_robot_data):
    path = tmp_path / "bench.json"
    assert main(["bench", "--terrains", "sand", "--duration", "0.1", "--sweep-cases", "2", "--repeats", "1",
                 "--soil-steps", "50", "--profile", "--solvers", "--robot", "go2_z1", "--json", str(path)]) == 0
    out = capsys.readouterr().out
    assert "(a) floor" in out and "sand" in out and "cases/min" in out and "peer floor" in out
    assert "wall time by method (exclusive)" in out and "controller tick" in out
    b = json.loads(path.read_text())
    for key in ("time_step", "floor_realtime_factor", "terrains", "osf_model_us", "osf_model_compiled_us", "sweep_cases_per_minute",
                "case_peak_memory_mb"):
        assert key in b
    r = b["terrains"]["sand"]
    for key in ("floor_realtime_factor", "stand_realtime_factor", "closed_loop_realtime_factor", "stand_over_floor",
                "closed_loop_over_floor", "leg_mpc_ms", "arm_mpc_ms", "soil_step_us"):
        assert key in r
    for key in ("p50", "p99", "max"):
        assert math.isfinite(r["leg_mpc_ms"][key]) and r["leg_mpc_ms"][key] > 0
    # Figures against independent expectations (not only their presence):
    # - the closed loop does the floor's plant work and more (soil, two MPCs): measured at 0.26-0.33
    #   of the floor; at or above it, something is not being run (each row against the floor
    #   measured beside it: the machine's speed drifts within a run);
    assert r["closed_loop_realtime_factor"] < r["floor_realtime_factor"]
    assert r["closed_loop_over_floor"] == pytest.approx(r["closed_loop_realtime_factor"] / r["floor_realtime_factor"])
    # - a percentile is ordered;
    for key in ("leg_mpc_ms", "arm_mpc_ms"):
        assert 0 < r[key]["p50"] <= r[key]["p99"] <= r[key]["max"]
    # - two workers cannot do more than twice the cases of one;
    s = b["sweep_cases_per_minute"]
    assert 0.5 < s["speedup"] <= 2.2 and s["speedup"] == pytest.approx(s["2"] / s["1"])
    # - the compiled soil kernel beats its plain-Python reference (the reason it exists; measured
    #   8.7x in `bench`, 16.6 against 144 us per step, with numba, the `fast` extra CI installs).
    if importlib.util.find_spec("numba"):
        assert r["soil_step_reference_us"]["per_step_us"] > 3.0 * r["soil_step_us"]["per_step_us"]
    assert set(b["sweep_cases_per_minute"]) == {"1", "2", "speedup"}
    assert r["soil_step_us"]["per_step_us"] > 0 and b["case_peak_memory_mb"] > 50
    assert r["soil_step_reference_us"]["per_step_us"] > 0
    # - the soil on a ground map is measured beside the flat one (the bound, 1.3x, is the
    #   note's figure: a printed benchmark, not a timed test).
    assert {"flat", "map"} <= set(b["soil_step_ground_us"])
    assert all(b["soil_step_ground_us"][k]["per_step_us"] > 0 for k in ("flat", "map"))
    # Each profile's methods and the C++ rest add up to the wall time it measured, and it saw the
    # systems each loop runs (the walking loop's swing legs and fast arm impedance too).
    for key, must in (("profile", {"SoilContactForce._SolveStep", "LegForceMpc._Tick", "ArmMotionMpc._Tick"}),
                      ("profile_walking", {"SoilContactForce._SolveStep", "LegForceMpc._Tick",
                                           "SwingLegController._Update", "ArmImpedance._Update"})):
        p = b[key]
        assert abs(sum(row["share"] for row in p["rows"]) - 1.0) < 1e-9, key
        assert {row["entry"] for row in p["rows"]} >= must, key
        assert all(row["us_per_step"] > 0 for row in p["rows"] if not row["entry"].startswith("Drake")), key
    assert set(b["robots"]) == {"paper", "go2_z1"}
    assert all(v["stand_realtime_factor"] > 0 and v["closed_loop"]["realtime_factor"] > 0 for v in b["robots"].values())
    assert set(b["walking"]) == {"trot", "pace", "walk"}
    for gait, w in b["walking"].items():
        assert w["realtime_factor"] > 0 and not w["fell"] and w["floor_realtime_factor"] > 0, gait
        assert w["over_floor"] == pytest.approx(w["realtime_factor"] / w["floor_realtime_factor"])
        assert 0 < w["leg_mpc_ms"]["p50"] <= w["leg_mpc_ms"]["p99"] <= w["leg_mpc_ms"]["max"]
        assert w["deadline_misses"]["leg"] >= 0
    # The solver comparison: every solver solved the same QPs, and agrees with the reference
    # (OSQP through Drake) to its tolerance (measured 1.5e-3 relative, daqp and clarabel).
    c = b["solvers"]
    assert c["qps"] > 0 and c["variables"] == 120 and c["solvers"]["osqp"]["agreement"] == 0.0
    for name, s in c["solvers"].items():
        assert s["agreement"] < 5e-3 and s["solve_ms"]["p50"] > 0, name
    k = b["ticks"]
    assert k["leg_tick_us"] > 0 and k["plant_step_us"] > 0 and k["tick_budget_us"] > 0
    # The MuJoCo peer row: present with the bench extra (CI installs it), None without it.
    if b["mujoco"] is not None:
        assert b["mujoco"]["step_us"] > 0 and b["mujoco"]["trunk_height_end"] > 0.5  # it stands
    elif os.environ.get("LOCOSOIL_REQUIRE_TOOLS"):
        raise AssertionError("mujoco is not installed (the bench extra)")
