"""The command line: outputs and one-line errors with exit code 2."""

import json
import subprocess
import sys

import pytest

from locosoil.diagrams.cli.main import main


def test_terrains_prints_table_I(capsys):
    assert main(["terrains"]) == 0
    out = capsys.readouterr().out
    for name in ("concrete", "gravel", "sand", "compact_clay", "loose_clay"):
        assert name in out


def test_stand_writes_json(tmp_path, capsys):
    path = tmp_path / "stand.json"
    assert main(["stand", "--terrain", "loose_clay", "--duration", "0.3", "--json", str(path)]) == 0
    data = json.loads(path.read_text())
    assert data["terrain"] == "loose_clay" and data["time_step"] == 5e-4
    assert set(data["sinkage"]) == {"front_left", "front_right", "rear_left", "rear_right"}


@pytest.mark.parametrize(
    "args, field",
    [
        (["stand", "--terrain", "mud"], "terrain"),
        (["stand", "--duration", "-1"], "duration"),
        (["stand", "--scenario-text", "{soil: {K_N: -5}}"], "soil.K_N"),
        (["stand", "--scenario-text", "{soil: {law: nonlinear, n: 0}}"], "soil.n"),
        (["stand", "--scenario-text", "{soil: {friction: -1}}"], "soil.friction"),
        (["stand", "--terrain", "concrete", "--soil-scheme", "explicit", "--time-step", "5e-4"], "time_step"),
        (["stand", "--scenario-text", "{soil: {bogus: 1}}"], "bogus"),
    ],
)
def test_bad_input_is_one_line_exit_2(args, field):
    r = subprocess.run([sys.executable, "-m", "locosoil.diagrams.cli", *args], capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    lines = [l for l in r.stderr.splitlines() if l.strip() and "DRAKE_DEPRECATED" not in l]
    assert len(lines) == 1, r.stderr
    assert field in lines[0] and "Traceback" not in r.stderr


def test_the_scenario_sets_the_duration_and_flags_override_only_when_passed(tmp_path):
    """`--scenario-text "{duration: 0.3}"` runs 0.3 s (reach's default is 5 s), from a scenario
    file too; an explicit --duration wins over both."""
    out = tmp_path / "a.json"
    assert main(["reach", "--scenario-text", "{duration: 0.3}", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["duration"] == pytest.approx(0.3)
    cases = tmp_path / "cases.yaml"
    cases.write_text("short:\n  terrain: gravel\n  duration: 0.2\n")
    assert main(["stand", "--scenario-file", str(cases), "--scenario-name", "short", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["duration"] == pytest.approx(0.2) and data["terrain"] == "gravel"
    assert main(["stand", "--scenario-file", str(cases), "--scenario-name", "short", "--duration", "0.1",
                 "--terrain", "sand", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["duration"] == pytest.approx(0.1) and data["terrain"] == "sand"


def test_controller_settings_come_from_the_scenario():
    from locosoil.diagrams.builders.closed_loop import MakeClosedLoop
    from locosoil.diagrams.scenario.schema import LoadScenario

    s = LoadScenario(scenario_text="{controller: {leg: {horizon: {prediction: 15}}, arm: {f_max: 40.0}}}")
    assert s.controller.leg.horizon.prediction == 15 and s.controller.arm.f_max == 40.0
    assert s.controller.arm.horizon.prediction == 10  # untouched fields keep their defaults
    diagram, _, _ = MakeClosedLoop(s)
    leg = diagram.GetSubsystemByName("leg_force_mpc")
    arm = diagram.GetSubsystemByName("arm_motion_mpc")
    assert leg.mpc.N == 15 and arm.mpc.N == 10 and arm.mpc.u_max.tolist() == [40.0] * 3


def test_every_flag_has_help_text():
    import argparse

    from locosoil.diagrams.cli.main import BuildParser

    missing = []
    sub = next(a for a in BuildParser()._actions if isinstance(a, argparse._SubParsersAction))
    for command, parser in sub.choices.items():
        missing += [f"{command} {'/'.join(a.option_strings) or a.dest}" for a in parser._actions
                    if not isinstance(a, argparse._HelpAction) and not a.help]
    assert not missing, missing


def test_reach_takes_a_terrain_file_and_inline_soil(tmp_path):
    soil = tmp_path / "my_soil.yaml"
    soil.write_text("K_N: 5.0e6\nB_N: 6.0e3\nK_H: 4.0e6\nB_H: 5.0e3\n")
    path = tmp_path / "reach.json"
    text = "{soil: {K_N: 5.0e6, B_N: 6.0e3, K_H: 4.0e6, B_H: 5.0e3, n: 1.0, friction: 0.8}}"
    assert main(["reach", "--terrain", str(soil), "--scenario-text", text, "--duration", "0.3",
                 "--json", str(path)]) == 0
    data = json.loads(path.read_text())
    assert data["terrain"] == "my_soil" and data["sim_step"] == 5e-4
    for field in ("target", "ee_final", "error_abs", "error_norm", "settle_time", "trunk_tilt_max_deg",
                  "trunk_height_change", "foot_slip_max", "sinkage_max", "mpc_solve_ms_p50",
                  "mpc_solve_ms_p99", "realtime_factor", "success"):
        assert field in data
    # Standing sinkage on this soil is load / K_N: 75 kg g / 4 / 5e6 ~ 37 um.
    assert 2e-5 < data["sinkage_max"] < 1e-4


def test_reproduce_one_case(tmp_path, capsys, robot_plant):
    import numpy as np

    from locosoil.analysis.outcome.metrics import end_effector_positions, window_mean
    from locosoil.diagrams.builders.closed_loop import STEADY_WINDOW
    from locosoil.diagrams.experiments.provenance import code_version
    from locosoil.models.soils.terrains import terrain

    out = tmp_path / "results"
    code = main(["reproduce", "--out", str(out), "--cases", "sand_1", "--duration", "2", "--no-replay"])
    printed = capsys.readouterr().out
    assert code == 0, printed
    assert "sand_1" in printed and "13.2 / 8.1 / 6.6" in printed  # the paper's row beside ours
    d = json.loads((out / "cases" / "sand_1.json").read_text())
    assert d["code_version"] == code_version()
    # The reported end effector against the logged state's own forward kinematics in a fresh
    # plant (not the loop's end-effector logger), averaged over the same final window, to 1e-9 m;
    # its error against the target is the JSON's per-axis error (measured 0.076 / 0.026 /
    # 0.071 mm at 2 s).
    logs = np.load(out / "cases" / "sand_1.npz")
    p_WE = window_mean(logs["times"], end_effector_positions(robot_plant, logs["state"]), STEADY_WINDOW)
    np.testing.assert_allclose(d["ee_final"], p_WE, atol=1e-9)
    np.testing.assert_allclose(d["error_abs"], np.abs(p_WE - np.array(d["target"])), atol=1e-9)
    assert max(d["error_abs"]) < 2e-4
    # The deepest foot against the closed form of a quarter of the weight on sand, m g / (4 K_N)
    # = 20.2 um: measured 21.7 um (the arm's reach loads the front feet); within 0-20 % above it.
    quarter = 75.0 * 9.81 / 4.0 / terrain("sand").K_N
    assert quarter <= d["sinkage_max"] <= 1.2 * quarter
    table = (out / "table_III.csv").read_text().splitlines()
    assert len(table) == 2 and table[1].startswith("sand_1,")


@pytest.mark.parametrize(
    "args, field",
    [
        (["reproduce", "--cases", "mud_1"], "--cases"),
        (["reproduce", "--workers", "0"], "--workers"),
        (["reproduce", "--random-targets", "-1"], "--random-targets"),
        (["reproduce", "--duration", "0"], "duration"),
        (["reach", "--target", "3", "0", "1"], "target"),
    ],
)
def test_reproduce_bad_input_is_one_line_exit_2(args, field):
    test_bad_input_is_one_line_exit_2(args, field)
