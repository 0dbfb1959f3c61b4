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
