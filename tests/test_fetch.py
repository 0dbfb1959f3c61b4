"""Fetch: the stance plan (closed-form geometry), the route (its integrated reference), the arm
target's switch, refusals, and one fetch simulated on sand."""

import math

import numpy as np
import pytest

from locosoil.diagrams.builders.fetch import (ACCEL_TIME, FETCH_ELEVATION_DEG, STANCE_REACH, TURN_TOLERANCE_DEG, PlanFetch,
                                     _segment)
from locosoil.models.robots.robot import RobotGeometry
from locosoil.models.errors import ParameterError
from locosoil.systems.locomotion.walking_leg_mpc import (CommandSegment, WalkCommand, _trapezoid, body_velocity,
                                              reference_path)

SHOULDER = RobotGeometry().shoulder_position_standing()


@pytest.mark.parametrize("target", [[2.5, 0.5, 1.1], [-2.0, 1.0, 1.0], [0.5, -2.0, 1.2], [4.0, -2.5, 0.9],
                                    [0.3, 0.1, 1.3], [-3.0, -3.5, 1.05]])
def test_stance_puts_the_target_ahead_at_the_stance_reach(target):
    """At the planned stance (the leg MPC's reference where the route ends, integrated tick by
    tick) the shoulder is STANCE_REACH from the target, and the target is straight ahead when
    the robot turned (within the turn tolerance when it did not). Tolerance 1 cm / 1 deg: the
    reference is a 20 ms Euler sum of the ramps, the plan their exact areas."""
    plan = PlanFetch(target)
    x, y, yaw = plan.stance_pose
    d = np.asarray(target) - np.array([x, y, SHOULDER[2]])
    assert abs(np.linalg.norm(d) - STANCE_REACH) < 0.01
    azimuth = math.degrees(math.atan2(d[1], d[0]) - yaw)
    azimuth = (azimuth + 180.0) % 360.0 - 180.0
    assert abs(azimuth) < (1.0 if plan.turn != 0.0 else TURN_TOLERANCE_DEG + 1.0)
    assert plan.reach_time < plan.duration


def test_segment_area_covers_the_amount():
    """A segment's ramped area times its rate is the amount to cover, for segments longer and
    shorter than a ramp (the triangle) and below a quarter ramp (the lowered rate)."""
    for amount, rate in ((3.0, 0.5), (0.3, 0.5), (0.05, 0.5), (2.6, 0.5)):
        dur, scale = _segment(amount, rate, ACCEL_TIME)
        t = np.linspace(0.0, dur + ACCEL_TIME, 20001)
        s = np.array([_trapezoid(0.0, dur, ACCEL_TIME, ti) for ti in t])
        area = float(np.sum(0.5 * (s[1:] + s[:-1]) * np.diff(t)))
        assert area * rate * scale == pytest.approx(amount, rel=1e-6)


def test_route_command_is_the_sum_of_its_segments():
    turn = CommandSegment(yaw_rate=0.5, start_time=0.5, stop_time=2.5)
    walk = CommandSegment(speed=0.5, start_time=3.5, stop_time=6.0)
    command = WalkCommand(speed=9.0, accel_time=1.0, stop_time=6.0, segments=[turn, walk])
    np.testing.assert_allclose(body_velocity(command, 0.5, 1.0), [0.0, 0.0, 0.25])
    np.testing.assert_allclose(body_velocity(command, 0.5, 3.0), [0.0, 0.0, 0.25])  # the turn ramps out
    np.testing.assert_allclose(body_velocity(command, 0.5, 3.5), [0.0, 0.0, 0.0])
    np.testing.assert_allclose(body_velocity(command, 0.5, 4.0), [0.25, 0.0, 0.0])
    _, path = reference_path(command, 0.5, 0.02, 8.0)
    assert path[-1, 2] == pytest.approx(0.5 * 2.0, abs=0.011)  # rad: the turn's area, to an Euler tick
    assert np.hypot(*path[-1, 0:2]) == pytest.approx(0.5 * 2.5, abs=0.011)  # m, straight along the new heading
    assert math.atan2(path[-1, 1], path[-1, 0]) == pytest.approx(1.0, abs=1e-6)


def test_trunk_frame_target_switches_to_the_world_point():
    from locosoil.systems.locomotion.trunk_frame_target import TrunkFrameTarget

    sys_ = TrunkFrameTarget([0.5, 0.0, 0.2], 7, 6, then=(1.0, [2.0, 1.0, 1.1]))
    ctx = sys_.CreateDefaultContext()
    x = np.r_[1.0, 0, 0, 0, 0.1, 0.2, 0.7, np.zeros(3), 0.3, 0, 0]  # level trunk moving at 0.3 m/s
    sys_.get_input_port(0).FixValue(ctx, x)
    np.testing.assert_allclose(sys_.GetOutputPort("target").Eval(ctx), [0.6, 0.2, 0.9])
    np.testing.assert_allclose(sys_.GetOutputPort("target_velocity").Eval(ctx), [0.3, 0.0, 0.0])
    ctx.SetTime(1.0)
    np.testing.assert_allclose(sys_.GetOutputPort("target").Eval(ctx), [2.0, 1.0, 1.1])
    np.testing.assert_allclose(sys_.GetOutputPort("target_velocity").Eval(ctx), np.zeros(3))


@pytest.mark.parametrize("target, words", [([3.0, 0.0, 2.0], "too high"), ([3.0, 0.0, 0.3], "too low"),
                                           ([6.0, 0.0, 1.1], "m away"), ([1.0, float("nan"), 1.0], "not a point")])
def test_unfetchable_targets_are_refused(target, words):
    with pytest.raises(ParameterError, match="--target") as e:
        PlanFetch(target)
    assert words in str(e.value) and "allowed" in str(e.value)


def test_fetch_height_band_spans_the_issue_band():
    """The issue asks for targets at 0.9-1.3 m: the band the stance reaches contains it."""
    lo, hi = (SHOULDER[2] + STANCE_REACH * math.sin(math.radians(e)) for e in FETCH_ELEVATION_DEG)
    assert lo <= 0.9 and hi >= 1.3
    for z in (0.9, 1.3):
        PlanFetch([3.0, 1.0, z])


def test_fetch_on_sand_reaches_within_a_millimetre():
    """A target 2.6 m ahead and 0.6 m left on sand: the robot turns 13 deg in place, trots
    1.5 m, stops and reaches. The issue's target is 1 mm per axis (bar 5 mm); the arm MPC is
    offset-free and the model exact, so the residual is what the legs' settling leaves."""
    from locosoil.diagrams.builders.fetch import RunFetch
    from locosoil.diagrams.scenario.schema import Scenario

    plan = PlanFetch([2.6, 0.6, 1.1])
    assert plan.turn != 0.0
    r, logs = RunFetch(Scenario(terrain="sand"), plan)
    assert not r.fell and r.success, r.failure
    # Measured: 5.9e-7 / 1.4e-7 / 3.3e-7 m; 2e-6 m bounds it (3.4x; the issue's target is 1 mm).
    assert max(r.error_abs) < 2e-6
    assert r.time_to_target is not None and r.time_to_target < plan.duration
    assert r.distance_walked == pytest.approx(abs(plan.walk_distance), rel=0.15)
    assert np.hypot(r.stance_pose["actual"][0] - r.stance_pose["planned"][0],
                    r.stance_pose["actual"][1] - r.stance_pose["planned"][1]) < 0.1
