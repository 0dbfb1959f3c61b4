"""Disturbances and faults in the closed loop: pushes held and not, payload, noise, injected
solver failures, a diverging run that stops with its cause and keeps its log and figures."""

import json

import numpy as np
import pytest

from locosoil.diagrams.builders.closed_loop import RunReach
from locosoil.diagrams.builders.realistic_robot import MakeControllerPlant
from locosoil.diagrams.experiments.margins import DisturbedScenario, Held
from locosoil.diagrams.experiments.reproduce import RunCase
from locosoil.diagrams.scenario.schema import LoadScenario
from locosoil.diagrams.builders.station import MakeStation
from locosoil.diagrams.experiments.table_iii import ReachCase
from locosoil.systems.sensing.state_noise import StateNoise

pytestmark = pytest.mark.slow


def test_push_impulse_is_exact_on_the_discrete_plant():
    station, info = MakeStation(LoadScenario(scenario_text="{push: {impulse: 12.5, time: 0.1, duration: 0.01}}"))
    push = station.GetSubsystemByName("trunk_push")
    h = info.time_step
    total = sum(push.force_at(k * h) * h for k in range(int(0.5 / h)))
    # 20 steps of 0.5 ms carry J / T each: the sum is J along +y (the default direction).
    np.testing.assert_allclose(total, [0.0, 12.5, 0.0], rtol=1e-12, atol=1e-12)


def test_state_noise_is_a_pure_function_of_time_and_seed():
    plant = MakeControllerPlant()
    a = StateNoise(plant, 0.01, 0.1, seed=3, time_step=5e-4)
    b = StateNoise(plant, 0.01, 0.1, seed=3, time_step=5e-4)
    c = StateNoise(plant, 0.01, 0.1, seed=4, time_step=5e-4)
    for t in (0.0, 0.00049, 1.2345):
        np.testing.assert_array_equal(a.sample(t)[0], b.sample(t)[0])
    np.testing.assert_array_equal(a.sample(0.0)[0], a.sample(0.00049)[0])  # one draw per step
    assert not np.array_equal(a.sample(0.0)[0], c.sample(0.0)[0])
    draws = np.concatenate([a.sample(k * 5e-4)[1] for k in range(400)])
    assert np.std(draws) == pytest.approx(0.1, rel=0.05)  # 9600 draws: 5 % is ~7 standard errors
    ctx = a.CreateDefaultContext()
    x = np.concatenate([plant.GetPositions(plant.CreateDefaultContext()), np.zeros(24)])
    a.get_input_port().FixValue(ctx, x)
    y = a.get_output_port().Eval(ctx)
    assert np.linalg.norm(y[0:4]) == pytest.approx(1.0, abs=1e-12)


def test_a_small_push_is_held_and_a_large_one_is_a_failed_case(tmp_path):
    held, _ = RunReach(DisturbedScenario("sand", "push_stance", 20.0, duration=4.0))
    assert Held(held) and held.success
    assert held.trunk_tilt_max_deg > 0.1  # the push did move the trunk (0.016 deg without it)
    big = ReachCase("sand_push150", DisturbedScenario("sand", "push_stance", 150.0, duration=4.0))
    d = RunCase(big, tmp_path, replay=False)  # a failed case, not a crash
    assert d["success"] is False and "error" not in d
    assert "trunk on the ground" in (d["failure"] or "") or max(d["error_abs"]) > 5e-3
    stored = json.loads((tmp_path / "cases" / "sand_push150.json").read_text())
    assert stored["success"] is False
    assert (tmp_path / "figures" / "sand_push150_end_effector.png").is_file()  # figures of the partial log


def test_injected_solver_failures_take_the_fallback_and_the_run_goes_on():
    s = LoadScenario(scenario_text="{terrain: sand, duration: 3.0, target: [1.0506, 0.2062, 1.2662], "
                                   "faults: {mpc_failure: [2.0, 2.1]}}")
    r, logs = RunReach(s)
    # 5 leg and 5 arm ticks in [2.0, 2.1) at 20 ms, each logged with the fallback status.
    assert r.mpc_fallbacks == 10 and r.first_fallback_time == pytest.approx(2.0)
    # A status sample holds the tick of one period before (logged before the same instant's update).
    failed = logs.mpc_times[logs.leg_status[0] != 0] - 0.02
    np.testing.assert_allclose(failed, [2.0, 2.02, 2.04, 2.06, 2.08], atol=1e-9)
    assert r.success and max(r.error_abs) < 1e-4


def test_unknown_payload_is_held_and_only_the_simulated_plant_has_it():
    s = DisturbedScenario("sand", "payload", 2.0, duration=4.0)
    station, _ = MakeStation(s)
    plant = station.GetSubsystemByName("plant")
    assert plant.CalcTotalMass(plant.CreateDefaultContext()) == pytest.approx(77.0)
    controller = MakeControllerPlant()
    assert controller.CalcTotalMass(controller.CreateDefaultContext()) == pytest.approx(75.0)
    r, _ = RunReach(s)
    assert Held(r)  # the observers absorb the unknown 19.6 N


def test_a_diverging_run_stops_naming_time_and_cause_and_keeps_its_log(tmp_path):
    # A soil 1000x softer than loose clay cannot carry the robot: the trunk reaches the ground.
    s = LoadScenario(scenario_text="{terrain: loose_clay, duration: 5.0, target: [1.0506, 0.2062, 1.2662], "
                                   "soil: {K_N: 300.0, B_N: 50.0}}")
    d = RunCase(ReachCase("sinks", s), tmp_path, replay=False)
    assert d["success"] is False
    assert d["failure"].startswith("trunk on the ground") and "at t = " in d["failure"]
    t_fail = float(d["failure"].split("at t = ")[1].split(" s")[0])
    logs = np.load(tmp_path / "cases" / "sinks.npz")
    assert logs["times"][-1] < 5.0 and logs["times"][-1] >= t_fail  # the partial log is kept
    assert (tmp_path / "figures" / "sinks_trunk.png").is_file()
