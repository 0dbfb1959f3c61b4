"""Push recovery by stepping: the StepTrigger's capture-point rule, the schedule's clock from the
Context, and the closed loop holding a push that standing alone does not."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from locosoil.diagrams.experiments.margins import MarginTasks, PushTable
from locosoil.diagrams.builders.push_recovery import DIRECTIONS_DEG, PushRecoveryRun, PushScenario
from locosoil.systems.locomotion.gait_schedule import GaitParams, GaitSchedule
from locosoil.systems.locomotion.step_trigger import StepTrigger, StepTriggerParams, capture_offset, next_clock
from locosoil.models.robots.robot import LEG_NAMES

NQ, NV = 25, 24


def test_capture_offset_is_velocity_over_omega():
    # xi - p = v / omega, omega = sqrt(g / h): 1 m/s at h = 0.981 m is 1 / sqrt(10) m.
    np.testing.assert_allclose(capture_offset([1.0, -2.0], 0.981, 9.81), np.array([1.0, -2.0]) / math.sqrt(10.0),
                               rtol=1e-15)


def _trigger_run(speeds, dt=0.002, params=None):
    """The trigger's clock [start, stop] after each of `speeds` (m/s, +x), one update each."""
    p = params or StepTriggerParams()
    clock, out = np.array([0.0, math.inf, math.inf]), []
    for k, v in enumerate(speeds):
        clock = next_clock(clock, k * dt, float(np.linalg.norm(capture_offset([v, 0.0], p.trunk_height))), 0.4, p)
        out.append(clock[1:])
    return np.array(out)


def test_the_system_outputs_its_clock_and_updates_by_the_rule():
    trig = StepTrigger(NQ, NV, 0.4)
    ctx = trig.CreateDefaultContext()
    assert np.all(np.isinf(trig.GetOutputPort("gait_clock").Eval(ctx)))
    x = np.zeros(NQ + NV)
    x[0], x[NQ + 4] = 1.0, 0.5  # 0.5 m/s to the left
    trig.GetInputPort("state").FixValue(ctx, x)
    sim = Simulator(trig, ctx)
    sim.AdvanceTo(0.011)  # updates at 0, 2, ..., 10 ms: the first one starts the clock
    np.testing.assert_array_equal(trig.GetOutputPort("gait_clock").Eval(ctx), [0.0, math.inf])


def test_trigger_starts_on_the_capture_point_and_stops_after_the_minimum_cycles():
    p = StepTriggerParams()
    v_trigger = p.trigger_distance * math.sqrt(p.gravity / p.trunk_height)  # m/s: 0.109
    # Standing, just under the threshold: never starts.
    assert np.all(np.isinf(_trigger_run([0.99 * v_trigger] * 50)[:, 0]))
    # Just over it at update 10 (t = 20 ms): starts there, then the trunk is at rest; the stop
    # comes at min_cycles periods (0.8 s = update 410), not before.
    speeds = [0.0] * 10 + [1.01 * v_trigger] + [0.0] * 500
    clock = _trigger_run(speeds)
    assert np.all(np.isinf(clock[:10, 0])) and clock[10, 0] == pytest.approx(0.020)
    stops = clock[:, 1]
    assert np.all(np.isinf(stops[:409])) and np.isfinite(stops[411])
    assert stops[411] == pytest.approx(0.020 + 0.8, abs=0.0021)  # within one update


def test_trigger_stops_after_max_cycles_if_the_trunk_never_settles():
    p = StepTriggerParams(max_cycles=3)
    clock = _trigger_run([0.5] * 700, params=p)  # always moving: 0.14 m of capture offset
    assert clock[0, 0] == 0.0 and np.isinf(clock[598, 1])
    assert clock[601, 1] == pytest.approx(3 * 0.4, abs=0.0021)  # within one update


def test_schedule_with_a_context_clock_is_the_schedule_built_with_those_times():
    base = GaitSchedule(GaitParams(gait="trot", start_time=math.inf, stop_time=math.inf))
    moved = base.with_clock(1.234, 2.5)
    ref = GaitSchedule(GaitParams(gait="trot", start_time=1.234, stop_time=2.5))
    for t in np.linspace(0.0, 3.5, 701):
        for leg in LEG_NAMES:
            assert moved.swing_window(leg, t) == ref.swing_window(leg, t)
    assert base.with_clock(math.inf, math.inf) is base
    assert np.all(base.contact_plan(5.0, 0.02, 10))  # never started: all stance


def test_margin_tasks_search_the_stepping_push_in_eight_directions():
    tasks = MarginTasks(["sand", "gravel"], ["push", "payload"])
    assert [d for t, k, d in tasks if t == "sand" and k == "push"] == list(DIRECTIONS_DEG) == list(range(0, 360, 45))
    assert ("sand", "payload", None) in tasks and len(tasks) == 2 * (8 + 1)
    rows = [{"terrain": "sand", "kind": "push", "direction_deg": d, "held": 50.0 + d, "failed": 60.0 + d}
            for d in DIRECTIONS_DEG]
    table = PushTable(rows)
    assert "| sand |" in table and table.rstrip().endswith("| 50 |")  # the least over the directions


@pytest.mark.slow
def test_stepping_holds_a_backward_push_that_standing_alone_does_not():
    # 100 N s backwards on sand (1.33 m/s on the 75 kg robot): measured, standing alone the
    # trunk falls (tilt past 30 deg in 0.6 s); stepping holds it, at rest again within 2 s.
    stand, _ = PushRecoveryRun("sand", 100.0, 180.0, stepping=False)
    assert stand.fell and not stand.held
    step, logs = PushRecoveryRun("sand", 100.0, 180.0)
    assert step.held and not step.fell, step.failure
    assert step.step_start is not None and step.step_start <= 0.01  # within 10 ms of the push
    assert step.steps >= 4  # at least one trot cycle (two pairs) of lift-offs
    assert step.rest_time is not None and step.rest_time <= 2.0
    assert step.trunk_tilt_max_deg <= 10.0
    # The trunk went backwards (the push's direction), and stands on all four feet at the end.
    s = logs["state"]
    assert s[4, -1] - s[4, 0] < -0.1 and np.all(logs["contact"][:, -1] > 0.5)


def test_push_scenario_directions():
    s = PushScenario("gravel", 30.0, 90.0)
    np.testing.assert_allclose(s.push.direction, [0.0, 1.0, 0.0], atol=1e-15)
    assert s.push.impulse == 30.0 and s.duration > s.push.time
