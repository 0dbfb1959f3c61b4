"""The trunk EKF's senses of a walking robot's feet (`foot_forces` connected): the touchdown's
height on the map, the slip gate per axis of the ground's frame and the sliding feet (systems/sensing/
trunk_state_estimator.py, EstimatorParams' `touch_force` and `sink_gate`)."""

import numpy as np
from pydrake.systems.analysis import Simulator

from locosoil.diagrams.builders.realistic_robot import MakeControllerPlant
from locosoil.systems.sensing.trunk_state_estimator import NE, EstimatorParams, TrunkStateEstimator

NQ, NV = 25, 24
PERIOD = 0.002  # s, the estimator's update
X_GROUP, P_GROUP = 0, 4  # the discrete state's groups: [p, v, quaternion, f, b_a, b_w], P


def _estimator(forces: bool, **params):
    plant = MakeControllerPlant()
    x = np.concatenate([plant.GetPositions(plant.CreateDefaultContext()), np.zeros(NV)])
    est = TrunkStateEstimator(plant, EstimatorParams(initial_position_sigma=0.0, initial_tilt_sigma=0.0,
                                                     initial_yaw_sigma=0.0, **params), period=PERIOD)
    ctx = est.CreateDefaultContext()
    est.GetInputPort("state").FixValue(ctx, x)
    est.GetInputPort("measured_acceleration").FixValue(ctx, [0.0, 0.0, 9.81])  # still: gravity only
    est.GetInputPort("measured_angular_velocity").FixValue(ctx, np.zeros(3))
    est.GetInputPort("joint_positions").FixValue(ctx, x[7:NQ])
    est.GetInputPort("joint_velocities").FixValue(ctx, np.zeros(18))
    est.GetInputPort("contact").FixValue(ctx, np.ones(4))
    if forces:
        est.GetInputPort("foot_forces").FixValue(ctx, np.tile([0.0, 0.0, 150.0], 4))
    sim = Simulator(est, ctx)
    sim.Initialize()
    return est, ctx, sim, x


def _set(ctx, dp=None, v=None, sigma_z=None):
    """Moves the filter's trunk by dp (m), sets its velocity v (m/s) and its height's sigma (m)."""
    xe = ctx.get_discrete_state(X_GROUP).value().copy()
    if dp is not None:
        xe[0:3] += dp
    if v is not None:
        xe[3:6] = v
    ctx.get_mutable_discrete_state(X_GROUP).SetFromVector(xe)
    if sigma_z is not None:
        P = ctx.get_discrete_state(P_GROUP).value().reshape(NE, NE).copy()
        P[2, 2] = sigma_z ** 2
        ctx.get_mutable_discrete_state(P_GROUP).SetFromVector(P.ravel())


def _landing(v_z: float) -> float:
    """The filter's height error (m) after all four feet lift, and land (loaded 300 N, the trunk
    and with it the still legs' feet moving at v_z) with its trunk 20 mm high and known to 20 mm."""
    est, ctx, sim, x = _estimator(forces=True)
    est.GetInputPort("contact").FixValue(ctx, np.zeros(4))
    est.GetInputPort("foot_forces").FixValue(ctx, np.zeros(12))
    sim.AdvanceTo(3 * PERIOD)  # lifted, then unloaded in the air
    _set(ctx, dp=[0.0, 0.0, 0.02], v=[0.0, 0.0, v_z], sigma_z=0.02)
    est.GetInputPort("foot_forces").FixValue(ctx, np.tile([0.0, 0.0, 300.0], 4))
    sim.AdvanceTo(4 * PERIOD)  # the load rises
    est.GetInputPort("contact").FixValue(ctx, np.ones(4))
    sim.AdvanceTo(5 * PERIOD)  # the swing legs flag the touchdown
    z = ctx.get_discrete_state(X_GROUP).value()[2]
    return z - x[6]


def test_a_touchdown_measures_the_trunk_height_on_the_map():
    """Four feet landing on flat ground (z = 0), loaded past touch_force (100 N) and stopped
    (under sink_gate, 0.05 m/s): each touch measures its kinematic point on the map with
    ground_noise 5 mm. Four such rows against a 20 mm prior leave about 6.25e-6 / (6.25e-6 +
    4e-4) = 1.5 % of the 20 mm error (0.3 mm; the attitude's coupling aside: bound 1 mm). A foot
    loaded while it still moves, down or up at 0.2 m/s (a swing's transient, 10-20 mm above the
    ground in the realistic runs), is no touch: the error is the 20 mm moved by the prediction's
    two updates of that velocity, 20 -+ 0.8 mm (closed form; to 1e-5 m)."""
    assert abs(_landing(0.0)) < 1e-3
    for v_z in (-0.2, 0.2):
        assert abs(_landing(v_z) - (0.02 + 2 * PERIOD * v_z)) < 1e-5


def test_a_sinking_foot_measures_the_velocity_in_the_tangent_plane_only():
    """Four stance feet whose kinematics say they sink at 0.2 m/s (the filter's trunk moving
    down at 0.2 m/s, the legs still) and slide 0.03 m/s forward: with the per-axis gate (sink_gate
    0.05 m/s, slip_gate 0.1 m/s) their tangential rows correct the forward velocity (to under
    half in 10 updates, 20 ms: measured 0.91 of it an update, the still stance having shrunk the
    velocity's prior), their normal rows are left out (v_z stays within 1 % of -0.2 m/s:
    gravity's reading predicts no change).
    Without `foot_forces` the gate is on the whole residual (0.2 > 0.1: the feet are slipping)
    and nothing measures the velocity: v_x stays 0.03 m/s."""
    est, ctx, sim, _ = _estimator(forces=True)
    sim.AdvanceTo(0.2)  # past stance_settle
    _set(ctx, v=[0.03, 0.0, -0.2])
    sim.AdvanceTo(0.2 + 10 * PERIOD)
    v = ctx.get_discrete_state(X_GROUP).value()[3:6]
    assert abs(v[0]) < 0.5 * 0.03 and abs(v[2] + 0.2) < 0.01 * 0.2
    est, ctx, sim, _ = _estimator(forces=False)
    sim.AdvanceTo(0.2)
    _set(ctx, v=[0.03, 0.0, -0.2])
    sim.AdvanceTo(0.2 + 10 * PERIOD)
    v = ctx.get_discrete_state(X_GROUP).value()[3:6]
    assert abs(v[0] - 0.03) < 1e-3 and abs(v[2] + 0.2) < 0.01 * 0.2


def test_a_velocity_error_above_the_gate_is_corrected_by_the_feet_s_points():
    """Four still stance feet under a filter whose forward velocity is 0.12 m/s wrong (the legs
    still): the residual is the filter's own error, not a slide.
    - Under the 0.15 m/s slip gate the feet's velocities measure it away (to under half in 10
      updates, 20 ms: measured 0.39 of it).
    - Under a 0.1 m/s gate every settled foot reads as sliding. Until this change they were all
      left out and the error stayed (within 1 mm/s): that is how the realistic transition course's
      dry sand locked every foot out, holding a 0.2 m/s error for up to 1 s (drift 2.58 % of 8 m,
      seed 4). Now, with every settled foot past the gate, their points are measured: they pull the
      velocity under the gate (0.102 m/s after 25 updates), the velocities rejoin, and after 50
      updates the error is 3.4 mm/s (bound 10), the position 3.0 mm off (bound 5)."""
    assert EstimatorParams().slip_gate == 0.15
    for gate, updates, bound in ((0.15, 10, 0.5 * 0.12), (0.1, 50, 0.01)):
        est, ctx, sim, x = _estimator(forces=True, slip_gate=gate)
        sim.AdvanceTo(0.2)  # past stance_settle
        _set(ctx, v=[0.12, 0.0, 0.0])
        sim.AdvanceTo(0.2 + updates * PERIOD)
        xe = ctx.get_discrete_state(X_GROUP).value()
        assert abs(xe[3]) < bound, (gate, xe[3])
        assert abs(xe[0] - x[4]) < 0.005


def test_a_sliding_foot_among_held_feet_is_left_out():
    """One stance foot whose encoders say it moves (the first leg's second joint at 1 rad/s: the
    foot at 0.66 m/s backwards under a still trunk), three still: the sliding foot is past the
    0.15 m/s gate and the others hold, so it is not measured and the filter's velocity stays exactly
    zero. With the gate at 100 m/s the same foot is measured as still and drags the velocity to
    0.098 m/s in 10 updates (so the first figure is the gate's doing)."""
    for gate in (0.15, 100.0):
        est, ctx, sim, _ = _estimator(forces=True, slip_gate=gate)
        sim.AdvanceTo(0.2)  # past stance_settle
        vj = np.zeros(18)
        vj[1] = 1.0  # rad/s, the first leg's second joint
        est.GetInputPort("joint_velocities").FixValue(ctx, vj)
        sim.AdvanceTo(0.2 + 10 * PERIOD)
        v = ctx.get_discrete_state(X_GROUP).value()[3:6]
        assert (np.abs(v).max() == 0.0) if gate == 0.15 else (np.linalg.norm(v) > 0.05), (gate, v)
