"""The walking models: gait tables (offsets, duty, transitions), swing trajectories (end points,
velocities, apex), Raibert footholds, and the MPC's per-move input bounds that keep a swing
foot's force at zero over the whole horizon."""

import math

import numpy as np
import pytest

from locosoil.models.robots.robot import LEG_NAMES
from locosoil.systems.locomotion.gait_schedule import GAIT_TABLE, GaitParams, GaitSchedule, SwingTrajectory, raibert_foothold

DT = 1e-3


def _stance_fraction(schedule, leg, t0, t1):
    ts = np.arange(t0, t1, DT)
    return np.mean([schedule.in_stance(leg, t) for t in ts])


@pytest.mark.parametrize("gait", ["trot", "pace", "walk"])
def test_each_foot_is_down_for_its_duty_and_pairs_move_together(gait):
    s = GaitSchedule(GaitParams(gait=gait, start_time=0.0))
    period, duty, offsets = GAIT_TABLE[gait]
    for leg in LEG_NAMES:  # over whole periods the stance fraction is the duty factor (to one sample)
        assert _stance_fraction(s, leg, 0.0, 4 * period) == pytest.approx(duty, abs=2 * DT / period)
    ts = np.arange(0.0, 2 * period, DT)
    plan = np.array([s.contact(t) for t in ts])
    legs = {leg: i for i, leg in enumerate(LEG_NAMES)}
    if gait == "trot":  # diagonal pairs in phase, the pairs in anti-phase
        assert np.all(plan[:, legs["front_left"]] == plan[:, legs["rear_right"]])
        assert np.all(plan[:, legs["front_right"]] == plan[:, legs["rear_left"]])
        assert np.all(plan[:, legs["front_left"]] != plan[:, legs["front_right"]])
    if gait == "pace":  # lateral pairs
        assert np.all(plan[:, legs["front_left"]] == plan[:, legs["rear_left"]])
        assert np.all(plan[:, legs["front_right"]] == plan[:, legs["rear_right"]])
        assert np.all(plan[:, legs["front_left"]] != plan[:, legs["front_right"]])
    if gait == "walk":  # statically stable: never fewer than three feet down; one swings at a time
        assert plan.sum(axis=1).min() == 3
        order = [LEG_NAMES[int(np.argmin(s.contact(period / 8 + k * period / 4)))] for k in range(4)]
        assert order == ["rear_left", "front_left", "rear_right", "front_right"]


def test_stand_before_start_and_after_stop_with_the_last_step_finished():
    s = GaitSchedule(GaitParams(gait="trot", start_time=0.5, stop_time=1.25))
    assert all(s.contact(t).all() for t in np.arange(0.0, 0.5, DT))  # standing before the start
    assert not s.contact(0.5).all()  # the diagonal pair with offset 0.5 lifts at once
    window = s.swing_window("front_left", 1.2)  # a swing that began before the stop ...
    assert window == pytest.approx((1.1, 1.3)) and window[0] < 1.25 < window[1]
    assert not s.in_stance("front_left", 1.28)  # ... is finished after it
    assert all(s.contact(t).all() for t in np.arange(window[1] + DT, 3.0, 0.01))  # then all down
    plan = s.contact_plan(1.0, 0.02, 10)
    assert plan.shape == (10, 4) and plan.dtype == bool
    np.testing.assert_array_equal(plan[3], s.contact(1.06))


def test_a_swing_window_is_the_same_to_the_last_bit_all_through_it():
    """The swing controller keys a swing by its lift-off time: every t inside one swing must give
    the identical window (a floating-point wobble of the lift-off time restarted swings in the
    air). Over 30 s of trot sampled every 2 ms, each leg's distinct windows are one per period."""
    s = GaitSchedule(GaitParams(gait="trot", start_time=0.5))
    for leg in LEG_NAMES:
        windows = sorted({s.swing_window(leg, t) for t in np.arange(0.5, 30.0, 0.002)} - {None})
        lifts = np.array([w[0] for w in windows])
        assert len(windows) >= 70
        assert np.diff(lifts).min() == pytest.approx(0.4, abs=1e-9), leg  # no near-duplicate windows
        for w in windows:
            assert w[1] - w[0] == pytest.approx(0.2, abs=1e-12)


def test_swing_trajectory_ends_at_rest_at_its_end_points_with_the_apex_midway():
    p0, p1 = (0.3, 0.2, 0.0), (0.42, 0.21, -0.004)
    tr = SwingTrajectory(p0, p1, 1.0, 1.2, 0.08)
    for t, p_end in ((1.0, p0), (1.2, p1)):
        p, v, a = tr.at(t)
        np.testing.assert_allclose(p, p_end, atol=1e-15)
        np.testing.assert_allclose(v, 0.0, atol=1e-12)
        np.testing.assert_allclose(a, 0.0, atol=1e-9)
    p, v, _ = tr.at(1.1)
    assert p[2] == pytest.approx(0.5 * (p0[2] + p1[2]) + 0.08)  # the bump's 1 at s = 1/2
    np.testing.assert_allclose(p[:2], 0.5 * (np.array(p0[:2]) + p1[:2]))
    # Velocities and accelerations are the derivatives of the positions (central differences).
    for t in (1.03, 1.1, 1.17):
        h = 1e-6
        (pm, vm, _), (pp, vp, _) = tr.at(t - h), tr.at(t + h)
        _, v, a = tr.at(t)
        np.testing.assert_allclose(v, (pp - pm) / (2 * h), rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(a, (vp - vm) / (2 * h), rtol=1e-5, atol=1e-6)


def test_raibert_foothold_leads_the_hip_and_corrects_the_velocity_error():
    hip = np.array([0.4, 0.2, 0.7])
    at_speed = raibert_foothold(hip, [0.5, 0.0, 0.0], [0.5, 0.0], 0.2, 0.7, 0.25)
    np.testing.assert_allclose(at_speed, [0.4 + 0.05, 0.2])  # half a stance of 0.5 m/s ahead
    too_fast = raibert_foothold(hip, [0.7, 0.0, 0.0], [0.5, 0.0], 0.2, 0.7, 0.25)
    assert too_fast[0] - at_speed[0] == pytest.approx(np.sqrt(0.7 / 9.81) * 0.2)  # steps further out
    clipped = raibert_foothold(hip, [5.0, 0.0, 0.0], [0.5, 0.0], 0.2, 0.7, 0.25)
    assert np.linalg.norm(clipped - hip[:2]) == pytest.approx(0.25)


def test_unknown_gait_is_refused():
    with pytest.raises(ValueError, match="allowed trot, pace, walk, stand"):
        GaitSchedule(GaitParams(gait="gallop"))


def test_swing_feet_carry_no_force_over_the_mpc_horizon():
    """The leg MPC's QP with per-move input bounds from the contact plan: a foot planned in swing
    at a move has its force bounded to zero there, and the solution respects it at every move."""
    from locosoil.systems.control.leg_model import NX, LegModel
    from locosoil.systems.control.linear_mpc import LinearMpc, MpcHorizon

    # A rigid trunk (75 kg, inertia diag(2, 5, 6) kg m^2) on feet at (+-0.3, +-0.2, -0.7) m from
    # its centre: w_dot = I^-1 sum r_i x f_i, v_dot = sum f_i / m.
    Psi = np.zeros((6, 12))
    feet = {"front_left": (0.3, 0.2), "front_right": (0.3, -0.2), "rear_left": (-0.3, 0.2), "rear_right": (-0.3, -0.2)}
    for i, leg in enumerate(LEG_NAMES):
        rx, ry = feet[leg]
        r = np.array([rx, ry, -0.7])
        cross = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
        Psi[0:3, 3 * i:3 * i + 3] = np.diag([1 / 2.0, 1 / 5.0, 1 / 6.0]) @ cross
        Psi[3:6, 3 * i:3 * i + 3] = np.eye(3) / 75.0
    A, B, Bw = LegModel(Psi, [1e6] * 4, [1e3] * 4, 0.02)
    h = MpcHorizon(0.02, 10, 10)  # every move free: the horizon spans a stance phase (0.2 s)
    lo = np.tile([-500.0, -500.0, 0.0], 4)
    hi = np.tile([500.0, 500.0, 1500.0], 4)
    mpc = LinearMpc(NX, 12, NX, h, Q=np.r_[np.full(12, 1e4), np.zeros(4)], R=1e-4, u_min=lo, u_max=hi)
    model = mpc.Condense(A, B, np.eye(NX))
    plan = GaitSchedule(GaitParams(gait="trot", start_time=0.0)).contact_plan(0.19, 0.02, 10)
    assert plan.any(axis=0).all() and not plan.all()  # every foot is down somewhere, up elsewhere
    u_lo, u_hi = np.tile(lo, (10, 1)), np.tile(hi, (10, 1))
    for k in range(10):
        for i in range(4):
            if not plan[k, i]:
                u_lo[k, 3 * i:3 * i + 3] = u_hi[k, 3 * i:3 * i + 3] = 0.0
    w = Bw @ np.r_[np.zeros(5), -9.81]  # gravity on the trunk: the stance feet must carry it
    sol = mpc.SolveWith(model, np.zeros(NX), np.zeros(NX), np.tile([0, 0, 184.0], 4), w=w,
                        u_min=u_lo, u_max=u_hi)
    assert sol.status == 0
    for k in range(10):
        for i in range(4):
            f = sol.plan[k, 3 * i:3 * i + 3]
            if not plan[k, i]:  # 1e-4 N: OSQP's tolerance (eps 1e-7) on forces of ~1e3 N
                np.testing.assert_allclose(f, 0.0, atol=1e-4)
    support = sum(sol.plan[0, 3 * i + 2] for i in range(4) if plan[0, i])
    assert support == pytest.approx(75.0 * 9.81, rel=0.05)  # the stance pair holds the weight


def _swing_controller(foot_lift: float, foot_speed: float, t: float, sensed_fz=None):
    """The swing controller's contact flags after one update at time t, the robot standing
    with the trunk raised by foot_lift (m) and moving down at foot_speed (m/s); sensed_fz (4, N):
    the feet's sensed normal forces on its `foot_forces` input (None: unconnected)."""
    from pydrake.multibody.plant import MultibodyPlant

    from locosoil.models.robots.robot import AddRobot
    from locosoil.systems.locomotion.swing_leg_controller import SwingLegController, SwingParams
    from locosoil.systems.locomotion.walking_leg_mpc import WalkCommand

    plant = MultibodyPlant(0.0)
    AddRobot(plant)
    plant.Finalize()
    schedule = GaitSchedule(GaitParams(gait="trot", start_time=0.5))
    swing = SwingLegController(plant, schedule, WalkCommand(speed=0.0), SwingParams(touchdown_force=10.0))
    ctx = swing.CreateDefaultContext()
    ctx.SetTime(t)
    x = plant.GetPositionsAndVelocities(plant.CreateDefaultContext())
    x[6] += foot_lift
    x[plant.num_positions() + 5] = foot_speed  # the trunk's (and so every foot's) vertical velocity
    swing.GetInputPort("state").FixValue(ctx, x)
    swing.GetInputPort("mpc_leg_torque").FixValue(ctx, np.zeros(12))
    if sensed_fz is not None:
        swing.GetInputPort("foot_forces").FixValue(ctx, np.column_stack([np.zeros((4, 2)), sensed_fz]).ravel())
    update = swing.EvalUniquePeriodicDiscreteUpdate(ctx)
    return update.get_vector(2).CopyToVector()  # the contact flags (LEG_NAMES order)


def test_touchdown_is_detected_from_kinematics_and_commanded_force():
    """front_left and rear_right swing in [0.7, 0.9] s (trot, start 0.5 s). Late in the swing a
    foot that has come to rest on the ground is detected as down; one still 5 cm up, or still
    moving down fast, is not; the stance pair is down throughout."""
    landed = _swing_controller(0.0, 0.0, 0.895)
    np.testing.assert_array_equal(landed, [1, 1, 1, 1])
    in_air = _swing_controller(0.05, 0.0, 0.895)
    np.testing.assert_array_equal(in_air, [0, 0, 0, 0])  # the stance pair is 5 cm up too: reaching down
    falling = _swing_controller(0.0, -0.3, 0.895)
    np.testing.assert_array_equal(falling[[0, 3]], [0, 0])  # not stopped yet: still swinging
    early = _swing_controller(0.0, 0.0, 0.75)  # at the ground early in the swing: not a touchdown
    np.testing.assert_array_equal(early[[0, 3]], [0, 0])


def test_a_stance_foot_sensed_pressing_stays_in_stance_wherever_it_looks():
    """The stance pair (front_right, rear_left) 5 cm above the ground it expects (a height estimate
    off by centimetres) is taken as lifted, unless the force observer senses it pressing: above
    `stance_force` (60 N) it stays in stance; 40 N does not hold it; the swing pair is unaffected."""
    lifted = _swing_controller(0.05, 0.0, 0.8)
    np.testing.assert_array_equal(lifted, [0, 0, 0, 0])
    pressing = _swing_controller(0.05, 0.0, 0.8, sensed_fz=[0.0, 300.0, 300.0, 0.0])
    np.testing.assert_array_equal(pressing, [0, 1, 1, 0])
    light = _swing_controller(0.05, 0.0, 0.8, sensed_fz=[300.0, 40.0, 40.0, 300.0])
    np.testing.assert_array_equal(light, [0, 0, 0, 0])


def test_the_stance_width_is_the_gaits_and_bad_widths_are_refused():
    # The pace draws its feet in to half the hips' width (STANCE_WIDTH); the others keep it; a width
    # of zero (the feet on the centre line) or beyond 1.5 is refused naming the field and the range.
    assert GaitSchedule(GaitParams(gait="pace")).stance_width == 0.5
    assert GaitSchedule(GaitParams(gait="trot")).stance_width == 1.0
    assert GaitSchedule(GaitParams(gait="pace", stance_width=0.8)).stance_width == 0.8
    for bad in (0.0, -0.5, 2.0):
        with pytest.raises(ValueError, match="stance_width = .*: allowed 0 < stance_width <= 1.5"):
            GaitSchedule(GaitParams(gait="pace", stance_width=bad))


@pytest.mark.parametrize("gait", ["trot", "pace", "walk", "stand"])
def test_the_contact_plan_is_in_stance_at_every_sample(gait):
    """contact_plan's arrays against in_stance at each of its samples, bit for bit (both compare
    the same floats), across the clock's start, a stop and the windows' edges."""
    rng = np.random.default_rng(1)
    for stop in (math.inf, 3.3):
        s = GaitSchedule(GaitParams(gait=gait, stop_time=stop))
        for t in np.r_[rng.uniform(0.0, 6.0, 300), np.arange(0.0, 6.0, 0.02)]:
            plan = s.contact_plan(t, 0.02, 10)
            assert np.array_equal(plan, [[s.in_stance(leg, t + k * 0.02) for leg in LEG_NAMES] for k in range(10)])


@pytest.mark.parametrize("gait", sorted(GAIT_TABLE))
def test_the_compiled_swing_windows_are_swing_window_s_bits(gait):
    """GaitSchedule.swing_windows (swing_kernel, compiled: the swing controller's) equals
    swing_window leg by leg, bit for bit (NaN for stance), at every 0.1 ms over 3 s from before the
    start to past the stop, and with an odd period."""
    for period in (None, 0.37):
        s = GaitSchedule(GaitParams(gait=gait, period=period, start_time=0.5, stop_time=2.5))
        out = np.zeros((4, 2))
        for t in np.arange(0.0, 3.0, 1e-4):
            s.swing_windows(t, out)
            for i, leg in enumerate(LEG_NAMES):
                w = s.swing_window(leg, t)
                assert (math.isnan(out[i, 0]) and math.isnan(out[i, 1])) if w is None else tuple(out[i]) == w
