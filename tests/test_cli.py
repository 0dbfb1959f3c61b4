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
