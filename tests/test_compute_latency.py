"""ComputeLatency: the controllers' output delayed by a fixed number of plant steps (closed form),
or by each tick's measured solve time; none at zero latency; the ring starts full of the first
command (no zero torques while it fills)."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, Sine

from locosoil.systems.sensing.compute_latency import ComputeLatency

H = 5e-4  # s, the plant step


def _run(latency, status_ms=None, t_end=0.02):
    b = DiagramBuilder()
    # A command that changes every step: u(t) = [cos(100 t), -cos(100 t)] (N m).
    src = b.AddSystem(Sine(np.array([1.0, 1.0]), np.array([100.0, 100.0]), np.array([np.pi / 2, -np.pi / 2])))
    lat = b.AddSystem(ComputeLatency(2, H, latency, max_steps=50))
    b.Connect(src.get_output_port(0), lat.GetInputPort("command"))
    if latency == "measured":
        s = b.AddSystem(ConstantVectorSource(np.array([0.0, status_ms, 0.0])))
        b.Connect(s.get_output_port(), lat.GetInputPort("status"))
    log_in = LogVectorOutput(src.get_output_port(0), b, H)
    log_out = LogVectorOutput(lat.GetOutputPort("command"), b, H)
    d = b.Build()
    sim = Simulator(d)
    sim.AdvanceTo(t_end)
    c = sim.get_context()
    return log_in.FindLog(c).data(), log_out.FindLog(c).data(), lat


@pytest.mark.parametrize("latency, steps", [(0.002, 4), (0.0021, 5), (0.0005, 1), (1e-4, 1)])
def test_a_fixed_latency_delays_by_its_steps_rounded_up(latency, steps):
    u, y, lat = _run(latency)
    assert lat.fixed_steps == steps
    # Logged at each step before its update: the output at step k is the input of step k - steps.
    np.testing.assert_allclose(y[:, steps:], u[:, :-steps], atol=1e-15)
    # Before that: the first command, held (the ring starts full of it), not zero.
    np.testing.assert_allclose(y[:, :steps], np.repeat(u[:, :1], steps, axis=1), atol=1e-15)


def test_zero_latency_passes_the_command_through():
    u, y, lat = _run(0.0)
    assert lat.fixed_steps == 0
    np.testing.assert_array_equal(y, u)


def test_measured_latency_takes_the_mpcs_own_solve_time():
    # A 1.2 ms solve: ceil(1.2 / 0.5) = 3 steps; a 0 ms one (the unconstrained path's ~0): none.
    u, y, _ = _run("measured", status_ms=1.2)
    np.testing.assert_allclose(y[:, 3:], u[:, :-3], atol=1e-15)
    u, y, _ = _run("measured", status_ms=0.0)
    np.testing.assert_array_equal(y, u)


def test_the_realistic_robot_delays_each_mpc_by_the_default_latency_and_the_ideal_none():
    from locosoil.diagrams import MakeClosedLoop, RealismPreset, Scenario
    from locosoil.diagrams.scenario.realism import DEFAULT_COMPUTE_LATENCY

    diagram, _, _ = MakeClosedLoop(Scenario(terrain="sand", realism=RealismPreset("realistic")))
    for mpc in ("leg_force_mpc", "arm_motion_mpc"):  # each MPC's own output, not the fast loops'
        lat = diagram.GetSubsystemByName(f"{mpc}_compute_latency")
        assert lat.fixed_steps == round(DEFAULT_COMPUTE_LATENCY / H) == 4
    diagram, _, _ = MakeClosedLoop(Scenario(terrain="sand", realism=RealismPreset("ideal", only="compute")))
    assert diagram.HasSubsystemNamed("leg_force_mpc_compute_latency")
    diagram, _, _ = MakeClosedLoop(Scenario(terrain="sand"))
    assert not diagram.HasSubsystemNamed("leg_force_mpc_compute_latency")


@pytest.mark.parametrize("value", [-0.001, 0.5, "fast", True])
def test_a_bad_compute_latency_is_one_line_naming_the_field(value):
    from locosoil.diagrams.scenario.realism import Realism, ValidateRealism
    from locosoil.models.errors import ParameterError

    with pytest.raises(ParameterError, match=r"realism.compute_latency .* allowed \[0, 0.1\] s or measured"):
        ValidateRealism(Realism(preset="realistic", compute_latency=value))
