"""Bad input, everywhere: one line naming the field and its allowed range, exit code 2, no
traceback. Run in-process through `main` (the CLI's own error path); test_cli.py runs a few as
real subprocesses."""

import pytest

from locosoil.diagrams.cli import main
from locosoil.diagrams.scenario import SCENARIOS_DIR


def _soil(text):
    return ["stand", "--duration", "0.1", "--scenario-text", text]


BAD = [
    # (arguments, what the one line must name)
    (["stand", "--terrain", "mud"], "terrain = 'mud'"),
    (["reach", "--terrain", "mud"], "allowed concrete, gravel, sand"),
    (["stand", "--duration", "-1"], "duration"),
    (["stand", "--duration", "0"], "duration"),
    (["stand", "--duration", "nan"], "duration"),
    (["stand", "--duration", "x"], "--duration"),
    (_soil("{soil: {K_N: -5}}"), "soil.K_N"),
    (_soil("{soil: {K_N: .inf}}"), "soil.K_N"),
    (_soil("{soil: {B_N: -1}}"), "soil.B_N"),
    (_soil("{soil: {K_H: 0}}"), "soil.K_H"),
    (_soil("{soil: {law: nonlinear, n: 0}}"), "soil.n"),
    (_soil("{soil: {law: nonlinear, n: -1}}"), "soil.n"),
    (_soil("{soil: {law: cubic}}"), "soil.law"),
    (_soil("{soil: {friction: -1}}"), "soil.friction"),
    (_soil("{soil: {K_N: abc}}"), "soil.K_N"),
    (_soil("{soil: {bogus: 1}}"), "soil.bogus"),
    (_soil("{bogus: 1}"), "bogus is an unknown scenario field"),
    (_soil("{push: {force: 1}}"), "push.force"),
    (_soil("{push: {impulse: -1}}"), "push.impulse"),
    (_soil("{push: {impulse: 5, direction: [0, 0, 0]}}"), "push.direction"),
    (_soil("{push: {duration: 0}}"), "push.duration"),
    (_soil("{payload: 100}"), "payload"),
    (_soil("{payload: -1}"), "payload"),
    (_soil("{state_noise: {position: -0.1}}"), "state_noise.position"),
    (_soil("{state_noise: {velocity: .nan}}"), "state_noise.velocity"),
    (_soil("{controller_model: {terrain: mud}}"), "controller_model.terrain"),
    (_soil("{controller_model: {stiffness_error: -1}}"), "controller_model.stiffness_error"),
    (_soil("{faults: {mpc_failure: [2, 1]}}"), "faults.mpc_failure"),
    (_soil("{time_step: 0.1}"), "time_step"),
    (_soil("{soil_scheme: rk4}"), "soil_scheme"),
    (_soil("{initial_trunk_xyz: [0, 0, 5]}"), "initial_trunk_xyz"),
    (_soil("{random_seed: -1}"), "random_seed"),
    (_soil("{target: [1, 2]}"), "target"),
    (_soil("{duration: abc}"), "duration"),
    (_soil("[1, 2]"), "scenario text"),
    (_soil("{a: ["), "--scenario-text"),
    (["stand", "--terrain", "concrete", "--soil-scheme", "explicit", "--time-step", "5e-4"], "stable only below"),
    (["reach", "--target", "3", "0", "1"], "m from the shoulder"),
    (["reach", "--target", "0.05", "0", "0.85"], "unreachable"),
    (["stand", "--scenario-file", "missing.yaml", "--scenario-name", "x"], "missing.yaml"),
    (["stand", "--scenario-file", str(SCENARIOS_DIR / "table_III.yaml"), "--scenario-name", "nope"], "scenario_name"),
    (["stand", "--scenario-file", str(SCENARIOS_DIR / "table_III.yaml")], "--scenario-name"),
    (["reproduce", "--cases", "mud_1"], "--cases"),
    (["reproduce", "--workers", "0"], "--workers"),
    (["reproduce", "--random-targets", "-1"], "--random-targets"),
    (["sweep", "--executor", "ray"], "--executor"),
    (["sweep", "--scheduler", "tcp://x:1"], "--scheduler"),
    (["sweep", "--push", "-5"], "--push"),
    (["sweep", "--payload", "50"], "--payload"),
    (["sweep", "--random-targets", "0"], "--random-targets"),
    (["sweep", "--terrains", "mud"], "--terrains"),
    (["sweep", "--duration", "0"], "--duration"),
    (["margins", "--kinds", "wind"], "--kinds"),
    (["margins", "--terrains", "mud"], "--terrains"),
    (["bench", "--duration", "-1"], "--duration"),
    (["bench", "--terrains", "mud"], "--terrains"),
    (["stability", "--terrain", "mud"], "--terrain"),
    (["nonsense"], "invalid choice"),
]


@pytest.mark.parametrize("args, field", BAD, ids=[f"{i:02d}" for i in range(len(BAD))])
def test_bad_input(args, field, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # nothing a bad input might write lands in the repository
    try:
        code = main(args)
    except SystemExit as e:  # argparse's own errors
        code = e.code
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2, err
    assert len(lines) == 1, err
    assert field in lines[0] and "Traceback" not in err
    assert lines[0].startswith("locosoil: error: ")


def test_the_table_has_at_least_30_cases():
    assert len(BAD) >= 30


def test_a_terrain_file_missing_a_field(tmp_path, capsys):
    f = tmp_path / "half.yaml"
    f.write_text("K_N: 1.0e6\n")
    assert main(["stand", "--terrain", str(f), "--duration", "0.1"]) == 2
    assert "soil.B_N is missing" in capsys.readouterr().err
