"""Linearization and stability: a closed-form 1-DoF case, finite differences of the station over
one step, and the closed-loop spectral radius against a simulated perturbation's decay."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import PrismaticJoint, SpatialInertia
from pydrake.systems.framework import DiagramBuilder, LeafSystem_
from pydrake.systems.primitives import Linearize
from pydrake.systems.scalar_conversion import TemplateSystem

from locosoil.analysis.dynamics import stability
from locosoil.analysis.dynamics.linearization import OneStep
from locosoil.diagrams.builders.linearization import LinearizeStation, MakeAnalysisStation, StandingEquilibrium
from locosoil.diagrams.scenario.schema import Push, Scenario
from locosoil.models.soils.terrains import terrain
from locosoil.systems.soil.soil_law import SoilLaw, normal_force

pytestmark = pytest.mark.slow


@TemplateSystem.define("_PointSoil_", T_list=[float, AutoDiffXd])
def _PointSoil_(T):
    class Impl(LeafSystem_[T]):
        """The soil's normal law (systems.soil.soil_law.normal_force) under one point mass
        on a vertical prismatic joint: generalized force f(d, d_dot), d = -z."""

        def _construct(self, law, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.law = law
            self.DeclareVectorInputPort("state", 2)
            self.DeclareVectorOutputPort("force", 1, self._calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.law, converter=converter)

        def _calc(self, context, output):
            z, zd = self.get_input_port().Eval(context)
            output.SetAtIndex(0, normal_force(self.law, -z, -zd))

    return Impl


def test_one_dof_mass_on_the_linear_soil_has_the_closed_form_eigenvalues():
    m, g = 20.0, 9.81
    soil = terrain("loose_clay")
    law = SoilLaw.FromParameters(soil, 1e-3)
    k, b = soil.K_N, soil.B_N
    builder = DiagramBuilder()
    plant = builder.AddSystem(MultibodyPlant(0.0))
    body = plant.AddRigidBody("mass", SpatialInertia.SolidSphereWithMass(m, 0.05))
    plant.AddJoint(PrismaticJoint("z", plant.world_frame(), body.body_frame(), [0, 0, 1]))
    plant.Finalize()
    soil_sys = builder.AddSystem(_PointSoil_[None](law))
    builder.Connect(plant.get_state_output_port(), soil_sys.get_input_port())
    builder.Connect(soil_sys.get_output_port(), plant.get_applied_generalized_force_input_port())
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    d0 = m * g / k  # the static sinkage
    # On the penetrating side (d_dot > 0, the damper acts): eq. 3 is linear there, so the
    # derivatives do not depend on how small d_dot is.
    plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(ctx), [-d0, -1e-12])
    lin = Linearize(diagram, ctx, equilibrium_check_tolerance=np.inf)
    ev = np.sort_complex(np.linalg.eigvals(lin.A()))
    a = b / (2 * m)
    root = np.sqrt(complex(k / m - a * a))  # -b/2m +- sqrt(k/m - (b/2m)^2) i (underdamped here)
    expected = np.sort_complex(np.array([-a - 1j * root, -a + 1j * root]))
    np.testing.assert_allclose(ev, expected, rtol=1e-9)
    (mode,) = stability.Modes(lin.A(), ["z", "z_dot"], 0.0)[:1]
    assert mode.frequency_hz == pytest.approx(np.sqrt(k / m) / (2 * np.pi), rel=1e-9)  # |s| = sqrt(k/m)
    assert mode.damping_ratio == pytest.approx(b / (2 * np.sqrt(k * m)), rel=1e-9)


@pytest.fixture(scope="module")
def sand_linearization():
    scenario = Scenario(terrain="sand")
    eq = StandingEquilibrium(scenario)
    eq.x[25:] = 0.0  # exactly still: d_dot = 0 at every foot
    return scenario, eq, LinearizeStation(scenario, eq)


def test_station_linearization_matches_finite_differences_over_one_step(sand_linearization):
    """Columns of A for the positions and all of B, against central differences of one step of
    the nonlinear station. (The velocity columns are left out: the damper acts only while a foot
    penetrates, so at d_dot = 0 the law has one-sided derivatives there.) Tolerance 1e-4: the
    linearization is exact, the differences' roundoff at 10 nm is ~1e-7 of a column."""
    scenario, eq, lin = sand_linearization
    station, _ = MakeAnalysisStation(scenario, eq)
    plant = station.GetSubsystemByName("plant")
    ctx = station.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(ctx)
    port = station.GetInputPort("actuation")

    def step(x, u):
        plant.SetPositionsAndVelocities(pc, x)
        port.FixValue(ctx, u)
        return OneStep(station, ctx)

    assert lin.equilibrium_residual < 1e-6
    # dx = 10 nm: the soil's damper branch is taken where the step ends, and a foot that ends it
    # slower than BRANCH_SPEED (1 mm/s) keeps the start's; 1 um on a stiff soil moves a foot's
    # end-of-step speed past it (one-sided differences, as for the velocity columns).
    for i in range(4, 25):  # trunk position and joint angles (the quaternion stays unit)
        dx = np.zeros(49)
        dx[i] = 1e-8
        fd = (step(eq.x + dx, eq.u) - step(eq.x - dx, eq.u)) / 2e-8
        np.testing.assert_allclose(fd, lin.A[:, i], rtol=1e-4, atol=1e-6 * max(1.0, np.abs(lin.A[:, i]).max()),
                                   err_msg=lin.state_names[i])
    for j in range(18):
        du = np.zeros(18)
        du[j] = 1e-3
        fd = (step(eq.x, eq.u + du) - step(eq.x, eq.u - du)) / 2e-3
        np.testing.assert_allclose(fd, lin.B[:, j], rtol=1e-4, atol=1e-9, err_msg=lin.input_names[j])
    assert lin.state_names[6] == "trunk_z" and lin.input_names[2] == "front_left_knee_motor"


def test_closed_loop_spectral_radius_predicts_a_perturbations_decay():
    from locosoil.diagrams.builders.closed_loop import RunReach
    from locosoil.diagrams.experiments.stability import ControllerModelsAt

    m = ControllerModelsAt(Scenario(terrain="sand"))
    leg = stability.LegClosedLoop(stability.MpcFeedback(m.leg_mpc), m.leg_A, m.leg_B, m.leg_Bw, m.leg_Psi,
                                  m.leg_observer_gain)
    rho = stability.SpectralRadius(leg)
    assert stability.IsControllable(m.leg_A, m.leg_B) and stability.IsObservable(m.leg_A, m.leg_mpc.C)
    # A small push (2 N s, sideways) once the reach has settled; the end-effector error's tail.
    s = Scenario(terrain="sand", duration=5.0, target=[1.0506, 0.2062, 1.2662],
                 push=Push(impulse=2.0, direction=[0.0, 1.0, 0.0], time=2.0))
    r, logs = RunReach(s)
    err = np.linalg.norm(logs.ee - np.array(s.target)[:, None], axis=0)
    tail = (logs.times >= 3.0)
    per_tick = np.exp(np.polyfit(logs.times[tail], np.log(err[tail]), 1)[0] * 0.02)
    # Measured: 0.970 per 20 ms in simulation, 0.970 predicted (the leg observer's 1 - 0.03).
    # 0.005 is about the fit's spread over the tail; it keeps the check inside the unit circle
    # (an unstable loop, >= 1, fails it, and so does a decay twice as fast, 0.94).
    assert rho < 1.0 and per_tick < 1.0
    assert per_tick == pytest.approx(rho, abs=0.005)
    assert r.success


def test_mpc_feedback_gains_reproduce_the_solvers_first_move(rng):
    """MpcFeedback's linear law is the MPC itself when no constraint binds (to 1e-9)."""
    from locosoil.systems.control.condensed_model import zoh_discretize
    from locosoil.systems.control.linear_mpc import LinearMpc, MpcHorizon

    A_c = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-2.0, -1.0, -0.5]])
    A, B = zoh_discretize(A_c, np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]), 0.02)
    mpc = LinearMpc(3, 2, 3, MpcHorizon(), Q=[10.0, 1.0, 0.1], R=0.01, Ru=0.001)
    mpc.SetModel(A, B, np.eye(3))
    K = stability.MpcFeedback(mpc)
    for _ in range(5):
        x0, u_prev, w, r, u_ref = (rng.normal(size=n) for n in (3, 2, 3, 3, 2))
        sol = mpc.Solve(x0, r, u_prev, w=w, u_ref=u_ref)
        assert mpc.last_method == "unconstrained"
        law = K.Kx @ x0 + K.Ku @ u_prev + K.Kw @ w + K.Kr @ r + K.Kref @ u_ref
        np.testing.assert_allclose(law, sol.u, rtol=1e-9, atol=1e-12)


def test_full_closed_loop_tick_map_has_the_observer_as_its_slowest_mode():
    """The whole closed loop (robot, soil, both MPCs, command), linearized by finite differences of
    the simulator over one 20 ms tick at a settled reach: its slowest live mode is the leg
    observer's 1 - 0.03 that the MPC-model analysis predicts (measured 0.9701), the 12 anchor
    coordinates are neutral (eigenvalue 1), and the flip mode sits inside the unit circle
    (measured -0.760)."""
    from locosoil.diagrams.experiments.stability import FullLoopMap

    m = FullLoopMap(Scenario(terrain="sand", target=[1.0506, 0.2062, 1.2662]), settle=2.0)
    ev = np.linalg.eigvals(m.Jacobian())
    neutral = np.abs(ev - 1.0) < 1e-6
    assert neutral.sum() == 12
    live = ev[~neutral]
    assert np.abs(live).max() == pytest.approx(0.97, rel=0.01)
    assert -1.0 < live.real.min() < -0.5
