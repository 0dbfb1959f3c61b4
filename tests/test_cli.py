"""The command line: outputs and one-line errors with exit code 2."""

import json
import subprocess
import sys

import pytest

from locosoil.diagrams.cli import main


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
    from locosoil.diagrams.closed_loop import MakeClosedLoop
    from locosoil.diagrams.scenario import LoadScenario

    s = LoadScenario(scenario_text="{controller: {leg: {horizon: {prediction: 15}}, arm: {f_max: 40.0}}}")
    assert s.controller.leg.horizon.prediction == 15 and s.controller.arm.f_max == 40.0
    assert s.controller.arm.horizon.prediction == 10  # untouched fields keep their defaults
    diagram, _, _ = MakeClosedLoop(s)
    leg = diagram.GetSubsystemByName("leg_force_mpc")
    arm = diagram.GetSubsystemByName("arm_motion_mpc")
    assert leg.mpc.N == 15 and arm.mpc.N == 10 and arm.mpc.u_max.tolist() == [40.0] * 3


def test_every_flag_has_help_text():
    import argparse

    from locosoil.diagrams.cli import BuildParser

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


def test_reproduce_one_case(tmp_path, capsys):
    out = tmp_path / "results"
    code = main(["reproduce", "--out", str(out), "--cases", "sand_1", "--duration", "2", "--no-replay"])
    printed = capsys.readouterr().out
    assert code == 0, printed
    assert "sand_1" in printed and "13.2 / 8.1 / 6.6" in printed  # the paper's row beside ours
    assert (out / "cases" / "sand_1.json").is_file() and (out / "table_III.csv").is_file()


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
