"""Walking: a trot on sand travels at the commanded speed (the issue's 3 s check, and a short
distance run through the CLI), pace holds its speed, and bad walking input is one line, exit 2."""

import json

import numpy as np
import pytest

from locosoil.diagrams.cli.main import main
from locosoil.diagrams.scenario.schema import Scenario
from locosoil.diagrams.builders.walking import RunWalk, WalkPlan

pytestmark = pytest.mark.slow


def test_a_3_s_trot_on_sand_travels_within_10_percent_of_the_command():
    walk, _ = WalkPlan("trot", 0.5, duration=3.0)
    r, logs = RunWalk(Scenario(terrain="sand", duration=3.0), walk)
    # Measured: mean speed 0.5003 m/s over 2.5-3.0 s (+0.06 %), tilt 0.63 deg, no fall.
    assert not r.fell and r.failure is None
    assert abs(r.speed_error) <= 0.10
    # Independent of the integrated reference the MPC tracks: the trunk's achieved horizontal
    # velocity, sample by sample, against the command; measured 0.094 m/s rms (the trot's step
    # sway, 19 % of the command). A walk 20 % slow would read 0.14 m/s.
    assert r.speed_window == "steady" and r.velocity_rms_error <= 0.12
    assert r.trunk_tilt_max_deg <= 3.0
    assert abs(r.heading_error_deg) <= 2.0
    assert r.success


def test_walk_cli_walks_a_distance_and_stops(tmp_path):
    out = tmp_path / "walk.json"
    assert main(["walk", "--terrain", "sand", "--gait", "trot", "--speed", "0.5", "--distance", "1.5",
                 "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    for key in ("terrain", "gait", "command", "distance_travelled", "mean_speed", "speed_error",
                "velocity_rms_error", "speed_window", "code_version", "git_commit", "heading_error_deg",
                "mpc_solve_ms", "deadline_misses",
                "trunk_height_rms_error", "trunk_tilt_max_deg", "foot_slip_max", "sinkage_max",
                "touchdown_timing_error_ms", "fell", "mpc_solve_ms_p50", "mpc_solve_ms_p99", "realtime_factor",
                "sim_step", "duration", "success", "failure"):
        assert key in d
    # It stops where asked: 1.5 m (the ramps add and remove half a ramp each), within 5 %.
    assert d["distance_travelled"] == pytest.approx(1.5, rel=0.05)
    assert d["success"] and not d["fell"]
    for mpc in ("leg", "arm"):
        ms = d["mpc_solve_ms"][mpc]
        assert 0 < ms["p50"] <= ms["p99"] <= ms["max"] and d["deadline_misses"][mpc] >= 0


def test_solve_time_figures_count_the_ticks_past_their_deadline():
    from locosoil.analysis.outcome.metrics import solve_time_figures

    times = np.arange(6) * 0.02  # s; the first sample (t = 0) is before the first tick
    status = np.array([[0] * 6, [99.0, 1.0, 2.0, 3.0, 25.0, 21.0], [0] * 6])  # ms in row 1
    figures, misses = solve_time_figures(times, status, 0.02)
    assert misses == 2 and figures["max"] == 25.0 and figures["p50"] == 3.0


@pytest.mark.parametrize("args, field", [
    (["walk", "--gait", "gallop", "--duration", "1"], "--gait"),
    (["walk", "--distance", "-1"], "--distance"),
    (["walk", "--gait", "walk", "--speed", "0.5", "--duration", "1"], "out of range for walk"),
    (["walk", "--speed", "0.5"], "one of --distance"),
    (["walk", "--yaw-rate", "5", "--duration", "1"], "--yaw-rate"),
])
def test_bad_walk_input_is_one_line_exit_2(args, field, capsys):
    assert main(args) == 2
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 1 and field in lines[0]


def test_the_gripper_is_held_while_the_base_walks():
    """The standard hold test: the base trots 0.3 m, the gripper holds its world position; and
    the carry: the gripper held in the trunk frame over a 1.5 m trot (the arm MPC told the
    target's velocity). Measured on sand: hold 3.32 mm max / 0.93 mm rms with OSQP, 3.36 / 0.93
    with daqp (gravel 3.40 / 0.92 and 3.16 / 0.93); carry 3.28 / 1.08 mm with either. Bounds about 2x: a regression to the old 8.5 mm hold fails.
    The 0.3 m hold is too short for a steady speed: it is judged over the whole walk (its
    distance against the command's, measured +0.008 %), and succeeds."""
    walk, total = WalkPlan("trot", 0.15, distance=0.3, hold="world")
    r, _ = RunWalk(Scenario(terrain="sand", duration=total), walk)
    assert not r.fell and r.distance_travelled == pytest.approx(0.3, rel=0.05)
    assert r.speed_window == "whole" and abs(r.speed_error) <= 0.01 and r.success and r.failure is None
    assert r.ee_frame == "world" and r.ee_deviation_max <= 0.007 and r.ee_deviation_rms <= 0.002
    walk, total = WalkPlan("trot", 0.5, distance=1.5)
    r, _ = RunWalk(Scenario(terrain="sand", duration=total), walk)
    assert r.ee_frame == "trunk" and r.ee_deviation_max <= 0.007 and r.ee_deviation_rms <= 0.0025
