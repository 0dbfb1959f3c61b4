"""Bad input, everywhere: one line naming the field and its allowed range, exit code 2, no
traceback. Run in-process through `main` (the CLI's own error path); test_cli.py runs a few as
real subprocesses."""

import pytest

from locosoil.diagrams.cli.main import main
from locosoil.diagrams.scenario.schema import SCENARIOS_DIR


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
    (_soil("{controller: {leg: {horizon: {prediction: 0}}}}"), "controller.leg.horizon.prediction"),
    (_soil("{controller: {leg: {horizon: {control: 20}}}}"), "controller.leg.horizon.control"),
    (_soil("{controller: {leg: {friction: -0.5}}}"), "controller.leg.friction"),
    (_soil("{controller: {leg: {observer_gain: 2}}}"), "controller.leg.observer_gain"),
    (_soil("{controller: {arm: {solver: gurobi}}}"), "controller.arm.solver"),
    (_soil("{controller: {arm: {f_max: 0}}}"), "controller.arm.f_max"),
    (_soil("{controller: {command: {wrist_kp: -1}}}"), "controller.command.wrist_kp"),
    (_soil("{controller: {leg: {bogus: 1}}}"), "controller.leg.bogus"),
    (_soil("{realtime_rate: -1}"), "realtime_rate"),
    (["stand", "--realtime-rate", "-2", "--duration", "0.1"], "realtime_rate"),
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


GOOD_SOIL = "K_N: 1.0e6\nB_N: 1.0e3\nK_H: 1.0e6\nB_H: 1.0e3\n"
BAD_FILES = [
    # (terrain file text, what the one line must name beside the file)
    ("K_N: 1.0e6\n", "B_N is missing"),
    ("K_N: [1.0e6\nB_N: 2\n", "does not parse as YAML: line 2"),
    ("K_N: 1.0e6\n  B_N: : 3\n", "does not parse as YAML: line 2"),
    (GOOD_SOIL + "stiffness: 3\n", "stiffness is an unknown soil field: allowed K_N"),
    (GOOD_SOIL.replace("1.0e6", "soft", 1), "K_N = 'soft' is out of range: allowed a number"),
    (GOOD_SOIL.replace("1.0e6", "-1.0e6", 1), "K_N = -1000000.0 is out of range"),
    (GOOD_SOIL + "friction: {mu: 1}\n", "friction"),
    ("[1, 2]\n", "allowed a YAML mapping of soil fields"),
]


BAD_SCENARIO_FILES = [
    ("a:\n  duration: [1\n", "does not parse as YAML: line"),
    ("a:\n  duraton: 1.0\n", "duraton is an unknown scenario field"),
    ("a:\n  push: {impulse: lots}\n", "push.impulse = 'lots'"),
    ("a:\n  controller: {arm: {q_velocity: [1]}}\n", "controller.arm.q_velocity"),
    ("a:\n  duration: -1\n", "duration = -1.0 is out of range"),
    ("a:\n  soil: {K_N: -5}\n", "soil.K_N"),
    ("a: 5\n", "scenario file"),
    ("a:\n  controller: {arm: {horizon: {period: 0.03}}}\n", "one controller period"),
]
FILE_CASES = ([("terrain file", "my_soil.yaml", t, m) for t, m in BAD_FILES]
              + [("scenario file", "cases.yaml", t, m) for t, m in BAD_SCENARIO_FILES])


@pytest.mark.parametrize("kind, name, text, message", FILE_CASES, ids=[f"file{i:02d}" for i in range(len(FILE_CASES))])
def test_a_bad_file_is_one_line_naming_the_file(kind, name, text, message, tmp_path, capsys):
    f = tmp_path / name
    f.write_text(text)
    args = (["stand", "--terrain", str(f), "--duration", "0.1"] if kind == "terrain file"
            else ["stand", "--scenario-file", str(f), "--scenario-name", "a"])
    assert main(args) == 2
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in lines[0]
    assert f"{kind} {f}" in lines[0] and message in lines[0], lines[0]


def test_a_missing_terrain_file_is_named(tmp_path, capsys):
    assert main(["stand", "--terrain", str(tmp_path / "nowhere.yaml")]) == 2
    assert "terrain file" in capsys.readouterr().err
