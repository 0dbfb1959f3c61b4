"""The whole-body closed loop as a Drake diagram: the paper's sand target 1 against the PD
baseline, its exported ports, a target changed mid-run, and its state living in the Context."""

import numpy as np
import pytest
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.analysis import InitializeParams, Simulator

from locosoil.diagrams.builders.closed_loop import DEFAULT_TARGET, FixScenarioInputs, MakeClosedLoop, RunReach
from locosoil.diagrams.scenario.schema import Scenario
from locosoil.diagrams.builders.stand import RunStand
from locosoil.models.robots.robot import LEG_NAMES, TRUNK
from locosoil.systems.soil.contact_state import CONTACT_STATE_SIZE, foot_force, penetration

TARGET_B = [1.1207, -0.2631, 1.2325]  # m, the paper's gravel target 2 (Table III), 0.48 m from sand target 1


@pytest.fixture(scope="module")
def sand_reach():
    return RunReach(Scenario(terrain="sand", duration=4.0, target=list(DEFAULT_TARGET)))


def test_reaches_sand_target_1(sand_reach):
    r, logs = sand_reach
    assert r.failure is None and r.success
    # Measured on this machine: 5.9e-9 m per axis at 4 s (the leg observer's tail, decaying
    # 4.6x per second), 0.011 deg of tilt, 1.0e-6 m of slip. The bounds are ~10x the
    # measurement: a controller that merely lands within the paper's millimetres fails them.
    assert max(r.error_abs) <= 1e-7
    assert r.trunk_tilt_max_deg <= 0.1
    assert r.foot_slip_max <= 1e-5
    assert r.mpc_fallbacks == 0
    assert r.settle_time < 2.0
    assert r.duration == pytest.approx(4.0)


def test_mpc_beats_the_pd_baseline(sand_reach):
    r, _ = sand_reach
    pd = RunStand(Scenario(terrain="sand", duration=4.0, target=list(DEFAULT_TARGET)))
    # The PD holds the IK angles with the standing pose's feedforward: gravity sags the arm.
    assert max(r.error_abs) < 0.1 * max(pd.ee_error_abs)


def test_the_closed_loop_exports_named_ports():
    diagram, _, _ = MakeClosedLoop(Scenario(terrain="sand"))
    inputs = {diagram.get_input_port(i).get_name(): diagram.get_input_port(i) for i in range(diagram.num_input_ports())}
    outputs = {diagram.get_output_port(i).get_name(): diagram.get_output_port(i)
               for i in range(diagram.num_output_ports())}
    assert set(inputs) == {"target", "applied_spatial_force"}
    assert inputs["target"].size() == 3
    assert {"robot_state", "end_effector_position", "contact_state", "leg_mpc_status", "arm_mpc_status",
            "actuation", "foot_forces", "ee_force", "body_poses"} <= set(outputs)
    sizes = {name: outputs[name].size() for name in ("robot_state", "end_effector_position", "contact_state",
                                                     "leg_mpc_status", "arm_mpc_status", "actuation")}
    assert sizes == {"robot_state": 49, "end_effector_position": 3, "contact_state": CONTACT_STATE_SIZE,
                     "leg_mpc_status": 3, "arm_mpc_status": 3, "actuation": 18}


def _errors(times, ee, target, t_end, window=0.5):
    mask = (times > t_end - window - 1e-9) & (times <= t_end + 1e-9)
    return np.abs(ee[:, mask].mean(axis=1) - np.asarray(target))


def test_a_target_changed_mid_run_is_tracked():
    """`target` fixed to A, simulated to 2.5 s, fixed to B, simulated to 5 s: B is reached within
    the bound that A met at 2.5 s (measured: A 6.1e-7 m, B 3.1e-7 m per axis, the observers' tail)."""
    s = Scenario(terrain="sand", duration=5.0)
    diagram, _, loggers = MakeClosedLoop(s)
    sim = Simulator(diagram)
    root = sim.get_mutable_context()
    diagram.GetInputPort("target").FixValue(root, np.array(DEFAULT_TARGET))
    sim.AdvanceTo(2.5)
    diagram.GetInputPort("target").FixValue(root, np.array(TARGET_B))
    sim.AdvanceTo(5.0)
    log = loggers["end_effector_position"].FindLog(sim.get_context())
    err_a = _errors(log.sample_times(), log.data(), DEFAULT_TARGET, 2.5)
    err_b = _errors(log.sample_times(), log.data(), TARGET_B, 5.0)
    bound = 5e-6  # m per axis: 8x A's measured error at 2.5 s; B starts 0.48 m away
    assert np.max(err_a) <= bound and np.max(err_b) <= bound
    assert np.linalg.norm(np.subtract(TARGET_B, DEFAULT_TARGET)) > 0.3  # a real move
    # The output port is the logged quantity.
    np.testing.assert_allclose(diagram.GetOutputPort("end_effector_position").Eval(sim.get_context()),
                               log.data()[:, -1], atol=1e-12)


def _all_state(diagram, context) -> np.ndarray:
    """Every discrete state group of the diagram (plant, soil, controllers), concatenated, with
    the MPCs' solve times (wall-clock measurements, status[1]) zeroed, and the MPCs' last plans."""
    groups = []
    for name in ("station", "leg_force_mpc", "arm_motion_mpc", "whole_body_command"):
        sys = diagram.GetSubsystemByName(name)
        xd = sys.GetMyContextFromRoot(context).get_discrete_state()
        for i in range(xd.num_groups()):
            v = xd.get_vector(i).get_value().copy()
            if name.endswith("_mpc"):
                v[sys.state_slices["status"].start + 1] = 0.0
            groups.append(v)
        if name.endswith("_mpc"):
            groups.append(sys.memory(sys.GetMyContextFromRoot(context)).plan.ravel())
    return np.concatenate(groups)


def _run(diagram, s, schedule, t_end):
    """An uncloned run with `target` fixed per (time, target) of `schedule`."""
    sim = Simulator(diagram)
    for t, target in schedule:
        if t > 0.0:
            sim.AdvanceTo(t)
        diagram.GetInputPort("target").FixValue(sim.get_mutable_context(), np.array(target))
    sim.AdvanceTo(t_end)
    return _all_state(diagram, sim.get_context())


def test_a_cloned_context_continues_independently_and_bit_identically():
    """Cloned at 1.0 s, two simulators of the one diagram, one of them given a new target,
    stepped alternately, reach 1.5 s each in the state of its own uncloned run (bit-identical):
    every controller's state is in the Context, and nothing of one run leaks into the other."""
    s = Scenario(terrain="sand", duration=1.5)
    diagram, _, _ = MakeClosedLoop(s)
    base = Simulator(diagram)
    FixScenarioInputs(diagram, base.get_mutable_context(), s)
    base.AdvanceTo(1.0)
    clones = [Simulator(diagram, base.get_context().Clone()) for _ in range(2)]
    diagram.GetInputPort("target").FixValue(clones[1].get_mutable_context(), np.array(TARGET_B))
    for sim in clones:
        sim.Initialize(InitializeParams(suppress_initialization_events=True))  # continue, don't restart
    for k in range(1, 11):  # interleaved: a shared hidden state would show
        for sim in clones:
            sim.AdvanceTo(round(1.0 + 0.05 * k, 9))  # exact ticks: 1.05 + ... by np.arange drifts off them
    base.AdvanceTo(1.5)
    a, b, c = (_all_state(diagram, sim.get_context()) for sim in (*clones, base))
    assert a.size > 49 + 12 and np.all(np.isfinite(a))
    np.testing.assert_array_equal(a, c)  # the clone and the run it was cloned from
    np.testing.assert_array_equal(a, _run(diagram, s, [(0.0, DEFAULT_TARGET)], 1.5))
    np.testing.assert_array_equal(b, _run(diagram, s, [(0.0, DEFAULT_TARGET), (1.0, TARGET_B)], 1.5))
    assert not np.array_equal(a, b)
    # A fresh Context starts the controllers afresh: the leg MPC's "started" flag is 0.
    leg = diagram.GetSubsystemByName("leg_force_mpc")
    assert leg.packed_state(leg.GetMyContextFromRoot(diagram.CreateDefaultContext()))["started"][0] == 0.0
    assert leg.packed_state(leg.GetMyContextFromRoot(base.get_context()))["started"][0] == 1.0


def test_applied_spatial_force_reaches_the_plant():
    """A constant 100 N sideways on the trunk through the exported `applied_spatial_force`: the
    feet's soil forces balance it (their lateral sum is -100 N once settled)."""
    s = Scenario(terrain="sand", duration=1.0)
    diagram, _, _ = MakeClosedLoop(s)
    plant = diagram.GetSubsystemByName("station").GetSubsystemByName("plant")
    push = ExternallyAppliedSpatialForce()
    push.body_index = plant.GetBodyByName(TRUNK).index()
    push.F_Bq_W = SpatialForce(np.zeros(3), np.array([0.0, 100.0, 0.0]))
    sim = Simulator(diagram)
    root = sim.get_mutable_context()
    FixScenarioInputs(diagram, root, s)
    diagram.GetInputPort("applied_spatial_force").FixValue(root, [push])
    sim.AdvanceTo(1.0)
    cs = diagram.GetOutputPort("contact_state").Eval(sim.get_context())
    lateral = sum(foot_force(cs, leg)[1] for leg in LEG_NAMES)
    assert lateral == pytest.approx(-100.0, rel=0.02)
    assert all(penetration(cs, leg) > 0.0 for leg in LEG_NAMES)


def test_controllers_expose_their_linearization():
    s = Scenario(terrain="sand", duration=0.1)
    diagram, info, _ = MakeClosedLoop(s)
    sim = Simulator(diagram)
    FixScenarioInputs(diagram, sim.get_mutable_context(), s)
    sim.AdvanceTo(0.03)
    root = sim.get_context()
    leg = diagram.GetSubsystemByName("leg_force_mpc")
    arm = diagram.GetSubsystemByName("arm_motion_mpc")
    A, B, C, D, Bw = leg.linearization(leg.GetMyContextFromRoot(root))
    assert A.shape == (16, 16) and B.shape == (16, 12) and C.shape == (16, 16) and D.shape == (16, 12)
    A, B, C, D, Bw = arm.linearization(arm.GetMyContextFromRoot(root))
    assert A.shape == (6, 6) and B.shape == (6, 3)
    # The arm's B is the ZOH of Lambda^-1 through a double integrator: its velocity block is
    # T Lambda^-1, symmetric positive definite.
    Bv = B[3:6]
    np.testing.assert_allclose(Bv, Bv.T, atol=1e-9)
    assert np.all(np.linalg.eigvalsh(0.5 * (Bv + Bv.T)) > 0)
    with pytest.raises(RuntimeError, match="no model yet"):
        leg.linearization(leg.GetMyContextFromRoot(diagram.CreateDefaultContext()))
