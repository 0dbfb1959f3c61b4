"""The whole-body closed loop on the paper's sand target 1, against the PD baseline."""

import numpy as np
import pytest

from locosoil.diagrams.closed_loop import DEFAULT_TARGET, MakeClosedLoop, RunReach
from locosoil.diagrams.scenario import Scenario
from locosoil.diagrams.stand import RunStand


@pytest.fixture(scope="module")
def sand_reach():
    return RunReach(Scenario(terrain="sand", duration=4.0, target=list(DEFAULT_TARGET)))


def test_reaches_sand_target_1(sand_reach):
    r, logs = sand_reach
    assert r.failure is None and r.success
    # The bounds: 2 mm per axis, 2 deg of tilt, 2 mm of slip (measured: < 1 um, 0.011 deg,
    # 0.0003 mm on this machine).
    assert max(r.error_abs) <= 2e-3
    assert r.trunk_tilt_max_deg <= 2.0
    assert r.foot_slip_max <= 2e-3
    assert r.mpc_fallbacks == 0
    assert r.settle_time < 2.0


def test_mpc_beats_the_pd_baseline(sand_reach):
    r, _ = sand_reach
    pd = RunStand(Scenario(terrain="sand", duration=4.0, target=list(DEFAULT_TARGET)))
    # The PD holds the IK angles with the standing pose's feedforward: gravity sags the arm.
    assert max(r.error_abs) < 0.1 * max(pd.ee_error_abs)


def test_controllers_expose_their_linearization():
    diagram, info, _ = MakeClosedLoop(Scenario(terrain="sand", duration=0.1))
    from pydrake.systems.analysis import Simulator

    sim = Simulator(diagram)
    sim.AdvanceTo(0.03)
    leg = diagram.GetSubsystemByName("leg_force_mpc")
    arm = diagram.GetSubsystemByName("arm_motion_mpc")
    A, B, C, D, Bw = leg.linearization()
    assert A.shape == (16, 16) and B.shape == (16, 12) and C.shape == (16, 16) and D.shape == (16, 12)
    A, B, C, D, Bw = arm.linearization()
    assert A.shape == (6, 6) and B.shape == (6, 3)
    # The arm's B is the ZOH of Lambda^-1 through a double integrator: its velocity block is
    # T Lambda^-1, symmetric positive definite.
    Bv = B[3:6]
    np.testing.assert_allclose(Bv, Bv.T, atol=1e-9)
    assert np.all(np.linalg.eigvalsh(0.5 * (Bv + Bv.T)) > 0)
