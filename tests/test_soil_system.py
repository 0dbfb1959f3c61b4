"""SoilContactForce in the station: ports, anchor slip, the backward-Euler property, stability."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from locosoil.diagrams.scenario.schema import Scenario
from locosoil.diagrams.builders.station import MakeStation, ResolveStation
from locosoil.models.robots.robot import LEG_NAMES
from locosoil.models.errors import ParameterError
from locosoil.systems.soil.contact_state import contact_field, foot_force, foot_position
from locosoil.systems.soil.soil_law import normal_force


def _station(terrain="sand", **kw):
    station, info = MakeStation(Scenario(terrain=terrain, **kw))
    context = station.CreateDefaultContext()
    plant = station.GetSubsystemByName("plant")
    soil = station.GetSubsystemByName("soil")
    return station, info, context, plant, soil


def _sink(plant, plant_context, depth, velocity=(0, 0, 0)):
    """Moves the trunk down so that each foot is `depth` (m) into the ground, with a trunk
    velocity (m/s)."""
    q = plant.GetPositions(plant_context)
    q[6] -= depth
    plant.SetPositions(plant_context, q)
    v = np.zeros(plant.num_velocities())
    v[3:6] = velocity
    plant.SetVelocities(plant_context, v)


def test_ports():
    station, info, context, plant, soil = _station()
    assert soil.GetInputPort("state").size() == 49
    assert soil.GetInputPort("actuation").size() == 18
    assert soil.GetOutputPort("contact_state").size() == 32
    station.GetInputPort("actuation").FixValue(context, np.zeros(18))
    forces = soil.GetOutputPort("spatial_forces").Eval(soil.GetMyContextFromRoot(context))
    assert len(forces) == 4
    # Feet on the undeformed ground (d = 0) are out of contact: no force in any direction.
    for f in forces:
        np.testing.assert_array_equal(f.F_Bq_W.get_coeffs(), np.zeros(6))


def test_anchor_moves_when_the_foot_slips():
    station, info, context, plant, soil = _station()
    station.GetInputPort("actuation").FixValue(context, np.zeros(18))
    pc = plant.GetMyMutableContextFromRoot(context)
    _sink(plant, pc, 1e-4)
    sc = soil.GetMyMutableContextFromRoot(context)
    cs = soil.GetOutputPort("contact_state").Eval(sc)
    a = np.zeros(12)
    for i, leg in enumerate(LEG_NAMES):  # every anchor under its foot ...
        a[3 * i: 3 * i + 2] = foot_position(cs, leg)[:2]
    p_fl = foot_position(cs, "front_left")[:2]
    a[0:2] = p_fl - np.array([0.01, 0.0])  # ... but front_left's 1 cm behind: K_H * 1 cm >> mu f_z
    sc.SetDiscreteState(0, a)
    cs = soil.GetOutputPort("contact_state").Eval(sc)
    fx, fy, fz = foot_force(cs, "front_left")
    assert fz > 0
    assert np.hypot(fx, fy) == pytest.approx(info.law.mu * fz, rel=1e-9)
    assert fx < 0  # pulls the foot back towards the anchor
    update = soil.NextAnchors(sc)
    new_anchor = update[0:2]
    # The anchor moved so that the spring alone gives the capped force: |p - a| = mu f_z / K_H.
    assert np.linalg.norm(p_fl - new_anchor) == pytest.approx(info.law.mu * fz / info.law.K_H, rel=1e-9)
    # Slip accumulated: the anchor's move. The implicit solve couples x and y through the feet's
    # mobility, so the force is not exactly along -x: 1 % of the colinear value.
    assert update[2] == pytest.approx(np.linalg.norm(new_anchor - a[0:2]), rel=1e-12)
    assert update[2] == pytest.approx(0.01 - info.law.mu * fz / info.law.K_H, rel=1e-2)
    # Feet that do not slip keep their anchor.
    np.testing.assert_array_equal(update[3:5], a[3:5])


def test_a_foot_released_in_the_soil_takes_its_anchor_along():
    """A foot 2 mm into sand whose anchor is 2 cm ahead: the implicit step's normal force comes out
    negative through the feet's coupling (measured), so the foot is released: no force, and, as
    Coulomb's law has it for a zero normal force, its anchor follows it (the slip is the anchor's
    move). With the anchor left 2 cm away the foot stayed released, sinking with no force, for 35
    ms of a walk (3 mm deep, then 5 kN when it was caught). The next step loads it."""
    station, info, context, plant, soil = _station()
    station.GetInputPort("actuation").FixValue(context, np.zeros(18))
    _sink(plant, plant.GetMyMutableContextFromRoot(context), 2e-3, velocity=(0, 0, -0.1))
    sc = soil.GetMyMutableContextFromRoot(context)
    cs = soil.GetOutputPort("contact_state").Eval(sc)
    a = np.zeros(12)
    for i, leg in enumerate(LEG_NAMES):
        a[3 * i: 3 * i + 2] = foot_position(cs, leg)[:2]
    p_fl = foot_position(cs, "front_left")[:2]
    a[0:2] = p_fl + np.array([0.02, 0.0])
    sc.SetDiscreteState(0, a)
    assert np.all(foot_force(soil.GetOutputPort("contact_state").Eval(sc), "front_left") == 0.0)
    update = soil.NextAnchors(sc)
    np.testing.assert_allclose(update[0:2], p_fl, atol=1e-12)
    assert update[2] == pytest.approx(0.02, rel=1e-9)
    np.testing.assert_array_equal(update[3:], a[3:])  # the loaded feet keep theirs
    sc.SetDiscreteState(0, update)
    assert foot_force(soil.GetOutputPort("contact_state").Eval(sc), "front_left")[2] > 0.0


@pytest.mark.parametrize("terrain", ["loose_clay", "sand", "concrete"])
@pytest.mark.parametrize("rate", [0.0, 0.1])  # m/s of the trunk into the ground
def test_force_is_the_law_at_the_end_of_the_step(terrain, rate):
    """Backward Euler: the force applied over [t, t+h] is the law at the state at t+h (up to its
    linearization over the step), not at t. Both rates keep the damper's condition through the
    step (0: the feet withdraw; 0.1 m/s: they keep penetrating)."""
    station, info, context, plant, soil = _station(terrain)
    station.GetInputPort("actuation").FixValue(context, np.zeros(18))
    pc = plant.GetMyMutableContextFromRoot(context)
    _sink(plant, pc, 1.5 * 190.0 / info.law.K_N, velocity=(0.0, 0.0, -rate))
    simulator = Simulator(station, context)
    simulator.Initialize()
    sc = soil.GetMyContextFromRoot(context)
    before = soil.GetOutputPort("contact_state").Eval(sc).copy()
    simulator.AdvanceTo(info.time_step)
    after = soil.GetOutputPort("contact_state").Eval(sc).copy()
    for leg in LEG_NAMES:
        f_applied = contact_field(before, leg, "f_z")
        f_start = normal_force(info.law, contact_field(before, leg, "d"), contact_field(before, leg, "d_dot"))
        f_end = normal_force(info.law, contact_field(after, leg, "d"), contact_field(after, leg, "d_dot"))
        # 5 %: the law is linearized about the start of the step and the feet's Jacobian moves
        # over it (measured: <= 0.1 % on loose clay and sand, 4 % on concrete).
        assert f_applied == pytest.approx(f_end, rel=5e-2), leg
        assert abs(f_applied - f_end) < 0.1 * abs(f_start - f_end), leg


def test_concrete_refuses_an_explicit_step_beyond_the_bound():
    with pytest.raises(ParameterError, match=r"time_step = 0.0005 .* stable only below 9\.\d+e-06 s"):
        ResolveStation(Scenario(terrain="concrete", soil_scheme="explicit", time_step=5e-4))
    info = ResolveStation(Scenario(terrain="concrete", soil_scheme="explicit"))
    assert info.time_step < info.explicit_bound  # chosen automatically below the bound


@pytest.mark.parametrize("terrain", ["compact_clay", "sand", "gravel"])
def test_explicit_soil_is_refused_at_the_paper_step_on_stiff_soils(terrain):
    with pytest.raises(ParameterError, match="soil_scheme: implicit"):
        ResolveStation(Scenario(terrain=terrain, soil_scheme="explicit", time_step=5e-4))


def test_plain_float_foot_kinematics_match_drake(rng):
    """foot_kinematics (the hot path's own leg chain) against Drake's, at random states."""
    from pydrake.multibody.tree import JacobianWrtVariable

    from locosoil.systems.multibody.leg_kinematics import foot_kinematics

    station, info, context, plant, soil = _station()
    pc = plant.CreateDefaultContext()
    for _ in range(5):
        q = plant.GetPositions(pc)
        q[0:4] = rng.normal(size=4)
        q[0:4] /= np.linalg.norm(q[0:4])
        q[4:7] = rng.normal(size=3)
        q[7:] = rng.uniform(-1.0, 1.0, size=len(q) - 7)
        v = rng.normal(size=plant.num_velocities())
        plant.SetPositions(pc, q)
        plant.SetVelocities(pc, v)
        P, U = foot_kinematics(soil._chains, np.concatenate([q, v]).tolist(), plant.num_positions())
        for i, leg in enumerate(LEG_NAMES):
            frame = plant.GetFrameByName(f"{leg}_foot")
            p = plant.CalcPointsPositions(pc, frame, np.zeros(3), plant.world_frame())[:, 0]
            J = plant.CalcJacobianTranslationalVelocity(pc, JacobianWrtVariable.kV, frame, np.zeros(3),
                                                        plant.world_frame(), plant.world_frame())
            np.testing.assert_allclose(P[i], p, atol=1e-12)
            np.testing.assert_allclose(U[i], J @ v, atol=1e-12)


def test_contact_state_accessors_name_the_layout():
    """The accessors read the documented layout, on a sample (32) and on a log (32 x N) alike,
    and refuse unknown legs or fields."""
    from locosoil.systems.soil.contact_state import CONTACT_STATE_SIZE, contact_state_names, penetration

    log = np.arange(CONTACT_STATE_SIZE * 3, dtype=float).reshape(CONTACT_STATE_SIZE, 3)
    names = contact_state_names()
    assert len(names) == CONTACT_STATE_SIZE == 32 and names[12] == "front_right.f_z"
    np.testing.assert_array_equal(foot_force(log, "front_right"), log[10:13])
    np.testing.assert_array_equal(foot_position(log[:, 1], "rear_right"), log[29:32, 1])
    assert penetration(log[:, 2], "rear_left") == log[16, 2]
    with pytest.raises(ValueError, match="allowed front_left"):
        penetration(log, "middle")
    with pytest.raises(ValueError, match="allowed d, d_dot"):
        contact_field(log, "front_left", "force")
