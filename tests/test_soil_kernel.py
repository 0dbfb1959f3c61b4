"""The compiled soil kernel against the plain-Python reference: the same forces, foot states,
slip flags, anchors and generalized forces to 1e-12 on random states of every contact pattern,
both schemes, linear and nonlinear law; and the generalized force against Drake's J^T f."""

import os

import numpy as np
import pytest

from locosoil.diagrams.scenario.schema import Scenario
from locosoil.diagrams.builders.station import MakeStation
from locosoil.models.robots.robot import LEG_NAMES
from locosoil.systems.soil import soil_kernel
from locosoil.systems.soil.contact_state import foot_force, foot_position, penetration
from locosoil.systems.control.joint_pd_controller import StaticBalance

# gravel eq. 4: the Newton passes and the cap inside the solve (its stiff damper slides landing feet)
CASES = [("sand", "implicit", "{}"), ("loose_clay", "implicit", "{soil: {law: nonlinear, n: 1.3}}"),
         ("gravel", "implicit", "{soil: {law: nonlinear, n: 1.3}}"),
         ("gravel", "explicit", "{time_step: 5.0e-5}"), ("concrete", "implicit", "{}")]


def test_numba_compiles_the_kernel_where_the_fast_extra_is_installed():
    if not soil_kernel.HAVE_NUMBA:
        if os.environ.get("LOCOSOIL_REQUIRE_TOOLS"):
            pytest.fail("numba is not installed (the fast extra)")
        pytest.skip("numba is not installed: the kernel runs as plain Python")
    assert hasattr(soil_kernel.soil_step, "signatures")  # a numba dispatcher, not the Python function


def _stations(terrain, scheme, text):
    from locosoil.diagrams.scenario.schema import LoadScenario

    s = LoadScenario(scenario_text=text, defaults=Scenario(terrain=terrain, soil_scheme=scheme))
    out = []
    for use_kernel in (True, False):
        station, info = MakeStation(s, soil_use_kernel=use_kernel)
        context = station.CreateDefaultContext()
        out.append((station, context))
    return out, info


@pytest.mark.parametrize("terrain, scheme, text", CASES, ids=[c[0] + "-" + c[1] + ("-eq4" if "nonlinear" in c[2] else "") for c in CASES])
def test_kernel_matches_the_reference_to_1e_12(terrain, scheme, text, rng):
    (kern, ref), info = _stations(terrain, scheme, text)
    plant = kern[0].GetSubsystemByName("plant")
    u0 = StaticBalance(plant, plant.CreateDefaultContext())[0]
    x0 = plant.GetPositionsAndVelocities(plant.CreateDefaultContext())
    checked = {"slipping": 0, "airborne": 0, "contact": 0}
    for trial in range(40):
        x = x0.copy()
        x[4:7] += rng.normal(scale=[0.01, 0.01, 0.0])
        x[6] -= rng.uniform(-2e-3, 4e-3)  # some feet above the ground, some in it
        x[7:25] += rng.normal(scale=0.05, size=18)
        x[25:] = rng.normal(scale=0.2, size=24)
        u = u0 + rng.normal(scale=5.0, size=18)
        anchors = None
        results = []
        for station, context in (kern, ref):
            p = station.GetSubsystemByName("plant")
            soil = station.GetSubsystemByName("soil")
            p.SetPositionsAndVelocities(p.GetMyMutableContextFromRoot(context), x)
            station.GetInputPort("actuation").FixValue(context, u)
            sc = soil.GetMyMutableContextFromRoot(context)
            if info.scheme == "implicit":
                sc.SetDiscreteState(1, soil.CalcMobility(x))  # the same mobility on both paths
            if anchors is None:  # anchors within a few mm of the feet: slip for some
                cs = soil.GetOutputPort("contact_state").Eval(sc)
                anchors = np.concatenate([[*(foot_position(cs, leg)[:2] + rng.normal(scale=2e-3, size=2)), 0.0]
                                          for leg in LEG_NAMES])
            sc.SetDiscreteState(0, anchors)
            results.append((soil.GetOutputPort("contact_state").Eval(sc).copy(),
                            soil.GetOutputPort("generalized_forces").Eval(sc).copy() if station is ref[0]
                            else soil.StepValues(sc)[0].copy(), soil.NextAnchors(sc)))
        (cs_k, tau_k, a_k), (cs_r, tau_r, a_r) = results
        scale = max(1.0, np.abs(cs_r).max())
        np.testing.assert_allclose(cs_k, cs_r, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(tau_k, tau_r, rtol=0, atol=1e-12 * max(1.0, np.abs(tau_r).max()))
        np.testing.assert_allclose(a_k, a_r, rtol=0, atol=1e-12)
        for i, leg in enumerate(LEG_NAMES):
            depth = penetration(cs_r, leg)
            checked["airborne" if depth <= 0 else "contact"] += 1
            checked["slipping"] += int(depth > 0 and not np.allclose(a_r[3 * i:3 * i + 2], anchors[3 * i:3 * i + 2]))
    assert all(v > 0 for v in checked.values()), checked  # every branch was exercised


def test_kernel_generalized_force_is_drakes_jacobian_transpose(rng):
    """The kernel's analytic J^T f against Drake's CalcJacobianTranslationalVelocity, to 1e-12."""
    (kern, _), _ = _stations("sand", "implicit", "{}")
    station, context = kern
    plant = station.GetSubsystemByName("plant")
    soil = station.GetSubsystemByName("soil")
    from locosoil.models.robots.robot import foot_frame_name
    from locosoil.systems.soil.soil_reference import feet_jacobian

    feet = [plant.GetFrameByName(foot_frame_name(leg)) for leg in LEG_NAMES]
    u0 = StaticBalance(plant, plant.CreateDefaultContext())[0]
    station.GetInputPort("actuation").FixValue(context, u0)
    for _ in range(10):
        pc = plant.GetMyMutableContextFromRoot(context)
        x = plant.GetPositionsAndVelocities(plant.CreateDefaultContext())
        quat = rng.normal(size=4) * [0.05, 0.05, 0.05, 0.05] + [1, 0, 0, 0]
        x[0:4] = quat / np.linalg.norm(quat)
        x[6] -= 3e-3
        x[7:25] += rng.normal(scale=0.1, size=18)
        plant.SetPositionsAndVelocities(pc, x)
        sc = soil.GetMyMutableContextFromRoot(context)
        sc.SetDiscreteState(1, soil.CalcMobility(x))
        cs = soil.GetOutputPort("contact_state").Eval(sc)
        sc.SetDiscreteState(0, np.concatenate([[*foot_position(cs, leg)[:2], 0.0] for leg in LEG_NAMES]))
        cs = soil.GetOutputPort("contact_state").Eval(sc)
        f = np.concatenate([foot_force(cs, leg) for leg in LEG_NAMES])
        tau = soil.StepValues(sc)[0]
        J = feet_jacobian(plant, pc, feet)
        np.testing.assert_allclose(tau, J.T @ f, rtol=0, atol=1e-12 * max(1.0, np.abs(f).max()))
        assert np.abs(f).max() > 1.0
