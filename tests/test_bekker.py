"""The Bekker-Wong / Janosi-Hanamoto soil: closed forms, plastic memory, dissipation, shear, the
kernel against the pure law, and the robot standing and stepping on it."""

import math

import numpy as np
import pytest

from locosoil.diagrams.scenario.schema import Scenario
from locosoil.diagrams.builders.stand import RunStand
from locosoil.diagrams.builders.station import MakeStation, ResolveStation
from locosoil.models.soils.bekker import BEKKER_NAMES, bekker_terrain
from locosoil.models.errors import ParameterError
from locosoil.systems.soil import bekker_kernel as K
from locosoil.systems.soil import bekker_law as L
from locosoil.systems.soil.contact_state import contact_field

H = 5e-4  # s, the paper's step


def law(name, **kw):
    return L.BekkerLaw.FromParameters(bekker_terrain(name, **kw))


def press_pad(lw, loads, mass=2.0, h=H):
    """A pad of `mass` kg pressed by the load profile `loads` (N per step, down) on the pure law,
    semi-implicit Euler; returns (z per step, f_z per step, the plastic depth at the end)."""
    z, v, z_p = 0.0, 0.0, 0.0
    zs, fs = [], []
    for F in loads:
        f = L.normal_force(lw, z, v, z_p)
        z_p = L.plastic_depth_after(lw, z, z_p)
        v += h * (F - f) / mass
        z += h * v
        zs.append(z)
        fs.append(f)
    return np.array(zs), np.array(fs), z_p


def ramp(F, t_ramp=2.0, t_hold=1.0, h=H):
    n1, n2 = int(t_ramp / h), int(t_hold / h)
    return np.concatenate([np.linspace(0.0, F, n1), np.full(n2, F)])


@pytest.mark.parametrize("name", BEKKER_NAMES)
def test_static_sinkage_of_a_pad_is_the_closed_form(name):
    # 1 % (the issue's): a quasi-static 2 s ramp to 184 N (a quarter of the robot) then 1 s held.
    lw = law(name)
    F = 184.0
    zs, _, _ = press_pad(lw, ramp(F))
    closed = (F / (lw.area * lw.k)) ** (1.0 / lw.n)
    assert closed == pytest.approx(bekker_terrain(name).static_sinkage(F), rel=1e-12)
    assert zs[-1] == pytest.approx(closed, rel=0.01)


@pytest.mark.parametrize("name", [n for n in BEKKER_NAMES if n != "snow"])
def test_a_dropped_robot_settles_on_the_closed_form_of_its_drop(name):
    """The robot falls 1 cm onto the soil (not put down at the closed form) and settles under
    the PD. The pads' history then has a closed form: the drop pressed each pad to its peak
    pressure sigma_peak along the virgin curve, z_peak = (sigma_peak / k)^(1/n), leaving the
    plastic depth z_p = z_peak - sigma_peak / K_e; at rest each pad stands on that elastic line
    at its own pressure, z = z_p + sigma / K_e (sigma = f_z / A); and the four loads carry the
    weight (75 kg, the plant's mass)."""
    from pydrake.systems.analysis import Simulator

    from locosoil.diagrams.builders.stand import BuildStandingLoop
    from locosoil.models.robots.robot import LEG_NAMES, RobotGeometry

    z0 = RobotGeometry().stand_height + 0.01
    diagram, info, loggers = BuildStandingLoop(Scenario(terrain=name, duration=2.0, initial_trunk_xyz=[0, 0, z0]))
    sim = Simulator(diagram)
    sim.AdvanceTo(2.0)
    root = sim.get_context()
    soil = diagram.GetSubsystemByName("station").GetSubsystemByName("soil")
    soil_context = soil.GetMyContextFromRoot(root)
    prints, feet = soil.Footprints(soil_context), soil.FeetMemory(soil_context)
    cs = loggers["contact_state"].FindLog(root)
    last = cs.sample_times() >= cs.sample_times()[-1] - 0.2
    lw = info.law
    loads = []
    for i, leg in enumerate(LEG_NAMES):
        z = float(contact_field(cs.data(), leg, "d")[last].mean())
        f = float(contact_field(cs.data(), leg, "f_z")[last].mean())
        loads.append(f)
        z_p, sigma_peak = prints[int(feet[i, 0]), 2], prints[int(feet[i, 0]), 3]
        z_peak = (sigma_peak / lw.k) ** (1.0 / lw.n)
        # Measured: z_p within 7e-18 m of the closed form (the kernel's own arithmetic); 1e-12.
        assert z_p == pytest.approx(z_peak - sigma_peak / lw.K_e, abs=1e-12), leg
        # The drop pressed harder than standing does: measured 1.5-3.2x the rest pressure.
        assert sigma_peak > 1.2 * f / lw.area
        # Measured: within 8.9e-7 (relative) on every workable soil; 5e-6 (was 1 %, against the
        # put-down's own closed form).
        assert z == pytest.approx(z_p + f / lw.area / lw.K_e, rel=5e-6), leg
        assert z >= L.static_sinkage(lw, f) * (1 - 1e-9)  # deeper than a gentle put-down would be
    # Measured: the loads sum to the weight within 4e-5 to 1.5e-4 (relative; the PD still settling
    # over the last 0.2 s); 5e-4.
    assert sum(loads) == pytest.approx(75.0 * 9.81, rel=5e-4)


def test_snow_is_a_failure_that_names_the_sinkage():
    r = RunStand(Scenario(terrain="snow", duration=0.5))
    assert r.finite and not r.success
    assert "sink" in r.failure and "max_sinkage" in r.failure
    assert max(r.sinkage.values()) > 0.15  # tens of centimetres


def test_reload_is_elastic_until_the_old_peak_then_virgin():
    lw = law("dry_sand")
    F1 = 184.0
    zs, fs, z_p = press_pad(lw, ramp(F1))
    z_peak = zs[-1]
    assert z_p == pytest.approx(z_peak - lw.k * z_peak**lw.n / lw.K_e, rel=1e-3)
    # Quasi-static unload and reload along the pure law (no dynamics): the reload to F1 sinks
    # only sigma / K_e from the plastic depth; past F1 the virgin curve again.
    for F in np.linspace(0.0, F1, 50):
        sigma = F / lw.area
        z_elastic = z_p + sigma / lw.K_e
        assert L.pressure(lw, z_elastic, z_p) == pytest.approx(sigma, rel=1e-9, abs=1e-9)
        assert z_elastic <= z_peak * (1 + 1e-6)
    rebound = z_peak - z_p
    assert rebound == pytest.approx(F1 / lw.area / lw.K_e, rel=2e-3)
    assert rebound < 0.01 * z_peak  # the footprint keeps 99 % of its depth
    F2 = 1.5 * F1
    z2 = bekker_terrain("dry_sand").static_sinkage(F2)
    assert L.pressure(lw, z2, z_p) == pytest.approx(L.virgin_pressure(lw, z2), rel=1e-12)
    # Dynamically: load F1, unload, reload F1 -> back to the first depth within the rebound.
    loads = np.concatenate([ramp(F1), np.linspace(F1, 0.0, 2000), np.linspace(0.0, F1, 4000), np.full(2000, F1)])
    zs2, _, z_p2 = press_pad(lw, loads)
    assert z_p2 == pytest.approx(z_p, rel=2e-3)  # no new yield below the old peak
    assert zs2[-1] == pytest.approx(z_peak, abs=2.0 * rebound)


@pytest.mark.parametrize("name", BEKKER_NAMES)
def test_a_closed_cycle_dissipates(name):
    # Work of the soil force on the pad over z: 0 -> z1 -> back to the floor -> z1 -> floor.
    lw = law(name)
    z1 = bekker_terrain(name).static_sinkage(184.0)
    z_p, work, z_prev = 0.0, 0.0, 0.0
    path = np.concatenate([np.linspace(0, z1, 4001), np.linspace(z1, 0.9 * z1, 2001)[1:],
                           np.linspace(0.9 * z1, z1, 2001)[1:], np.linspace(z1, 0.0, 4001)[1:]])
    f_prev = 0.0
    for z in path:
        f = L.normal_force(lw, z, 0.0, z_p)
        work += 0.5 * (f + f_prev) * (z - z_prev)  # done on the soil
        z_p = L.plastic_depth_after(lw, z, z_p)
        z_prev, f_prev = z, f
    virgin = lw.area * lw.k * z1 ** (lw.n + 1) / (lw.n + 1)
    assert work > 0.0
    assert work == pytest.approx(virgin - 0.5 * lw.area * lw.k**2 * z1 ** (2 * lw.n) / lw.K_e, rel=0.01)


def test_janosi_shear_and_the_traction_limit():
    lw = law("sandy_loam")
    fz = 300.0
    T = lw.area * lw.c + fz * lw.tan_phi
    assert T == pytest.approx(bekker_terrain("sandy_loam").traction_limit(fz))
    for j in (1e-9, 1e-4, 0.003, 0.01, 0.03, 0.2):
        fx, fy, _ = L.shear_force(lw, fz, j, 0.0)
        assert -fx == pytest.approx(T * (1.0 - math.exp(-j / lw.K_shear)), rel=1e-9)
        assert fy == 0.0
        assert K.janosi_factor(j, lw.K_shear) == pytest.approx(L.janosi_factor(j, lw.K_shear), rel=1e-15)
    fx, fy, slipping = L.shear_force(lw, fz, 0.001, 0.0, 50.0, 0.0)  # 50 m/s: the damper saturates
    assert math.hypot(fx, fy) == pytest.approx(T, rel=1e-12) and slipping
    assert L.shear_force(lw, fz, 0.0, -0.002)[1] > 0.0  # opposes the displacement


@pytest.mark.parametrize("name", BEKKER_NAMES)
def test_kernel_pressure_matches_the_pure_law(name):
    lw = law(name)
    v = np.array(lw.as_vector())
    rng = np.random.default_rng(0)
    for _ in range(200):
        z_p = rng.uniform(0.0, 0.05)
        z = z_p + rng.uniform(1e-6, 0.05)
        sigma, dsigma, virgin = K.pad_pressure(v, z, z_p)
        assert sigma == pytest.approx(L.pressure(lw, z, z_p), rel=1e-12)
        eps = 1e-9 * max(z, 1e-3)
        if abs(L.virgin_pressure(lw, z) - lw.K_e * (z - z_p)) > 1e-3 * sigma:  # away from the kink
            fd = (L.pressure(lw, z + eps, z_p) - L.pressure(lw, z - eps, z_p)) / (2 * eps)
            assert dsigma == pytest.approx(fd, rel=1e-4)


def _station_context(name, scheme="explicit"):
    s = Scenario(terrain=name, soil_scheme=scheme, time_step=H)
    diagram, info = MakeStation(s)
    ctx = diagram.CreateDefaultContext()
    diagram.GetInputPort("actuation").FixValue(ctx, np.zeros(18))
    diagram.ExecuteInitializationEvents(ctx)
    return diagram, info, ctx


def test_the_system_applies_the_law_at_the_state():
    # Explicit scheme: the force is the law at the state (to 1e-9 relative); a foot sinking at
    # 0.1 m/s with its footprint preloaded at the initial sinkage.
    diagram, info, ctx = _station_context("dry_sand")
    plant = diagram.GetSubsystemByName("plant")
    soil = diagram.GetSubsystemByName("soil")
    pc = plant.GetMyMutableContextFromRoot(ctx)
    v = plant.GetVelocities(pc)
    v[5] = -0.1  # the trunk sinks at 0.1 m/s
    plant.SetVelocities(pc, v)
    cs = diagram.GetOutputPort("contact_state").Eval(ctx)
    prints = soil.Footprints(soil.GetMyContextFromRoot(ctx))
    assert len(prints) == 4
    lw = info.law
    for i, leg in enumerate(("front_left", "front_right", "rear_left", "rear_right")):
        z, zdot = contact_field(cs, leg, "d"), contact_field(cs, leg, "d_dot")
        assert zdot == pytest.approx(0.1, rel=1e-9)
        expected = L.normal_force(lw, z, zdot, prints[i, 2])
        assert contact_field(cs, leg, "f_z") == pytest.approx(expected, rel=1e-9)
        assert expected > lw.area * L.virgin_pressure(lw, z)  # the damper pushes back


@pytest.mark.parametrize("scheme", ["implicit", "explicit"])
@pytest.mark.parametrize("name", BEKKER_NAMES)
def test_stable_at_the_papers_step(name, scheme):
    # Explicit bound (A K_e, A R on the foot's effective mass) above 0.5 ms on every soil; both
    # schemes stand 1 s, finite and level, at the closed-form sinkage within 3 % (snow too: the
    # soil is stable, only the legs cannot work there).
    info = ResolveStation(Scenario(terrain=name, soil_scheme=scheme))
    assert info.explicit_bound > H and info.time_step == H
    r = RunStand(Scenario(terrain=name, soil_scheme=scheme, duration=1.0))
    assert r.finite and r.trunk_tilt_max_deg < 2.0
    for leg, z in r.sinkage.items():
        assert z == pytest.approx(r.sinkage_analytic[leg], rel=0.03), leg


def test_explicit_beyond_the_bound_is_refused():
    info = ResolveStation(Scenario(terrain="lete_sand", soil_scheme="explicit"))
    with pytest.raises(ParameterError, match="time_step"):
        ResolveStation(Scenario(terrain="lete_sand", soil_scheme="explicit", time_step=1.5 * info.explicit_bound))


def test_footprints_are_found_again_and_rings_wrap():
    prints = np.zeros(1 + K.PRINT_FIELDS * 3)
    for j, (x, y) in enumerate([(0.0, 0.0), (0.3, 0.0), (0.6, 0.0)]):
        prints[1 + 5 * j:1 + 5 * j + 5] = [x, y, 0.01 * (j + 1), 1e4, 0.1 * j]
    prints[0] = 3
    assert K.find_footprint(prints, 0.31, 0.02, 0.05) == 1
    assert K.find_footprint(prints, 0.45, 0.0, 0.05) == -1
    from locosoil.systems.soil.bekker_soil_force import footprint_rows

    prints[0] = 5  # two overwritten: the oldest first
    rows = footprint_rows(prints)
    assert rows[0, 0] == 0.6 and len(rows) == 3


def test_a_trot_leaves_footprints_where_it_stepped():
    # 3 s of trot at 0.5 m/s on dry sand, 1 m: the four standing prints stay (deepened by the
    # trot's two-foot loads), new ones are made ahead, every one is a plastic hole (z_p > 0), and
    # each records when it was made.
    from locosoil.diagrams.builders.walking import RunWalk, WalkPlan

    walk, _ = WalkPlan("trot", 0.5, duration=3.0)
    r, logs = RunWalk(Scenario(terrain="dry_sand", duration=3.0), walk)
    assert not r.fell and r.trunk_tilt_max_deg < 3.0
    fp = logs["footprints"]
    assert len(fp) >= 12 and np.all(fp[:, 2] > 0.0)
    assert fp[:, 0].max() > fp[:4, 0].max() + 0.5
    standing = bekker_terrain("dry_sand").static_sinkage(184.0)
    assert np.all(fp[:4, 2] > 0.9 * standing)
    t_made = fp[:, 4]
    assert np.all(t_made[:4] == 0.0) and np.all(np.diff(t_made) >= 0.0) and t_made[-1] > 2.0
    assert t_made[4] >= walk.gait.start_time
    # No print is deeper than the virgin curve under the largest load any foot carried (the soil's
    # damping only delays the sinkage): measured 83.5 mm against its closed form's 126 mm at
    # 1247 N (76.2 mm with the pyramid circumscribing Coulomb's cone, whose feet slid 139 mm a
    # stance against 54 mm now; the bound here was 80 mm, with no reason stated).
    f_z = logs["contact_state"][4::8]
    assert r.sinkage_max <= bekker_terrain("dry_sand").static_sinkage(float(f_z.max()))


@pytest.mark.slow
@pytest.mark.parametrize("soil", ["dry_sand", "clayey_soil"])
def test_the_pace_holds_5_m_on_dry_sand_and_clayey_soil(soil, monkeypatch):
    """Issue 25's pace: 0.3 m/s for 5 m, the soil learnt, then a stop and a settle. Its roll held on
    one side's pair takes |f_y| / f_z ~ 0.41 with the feet under the hips, more than either soil's
    traction (0.35 at dry sand's shear modulus, 0.27-0.31 on clayey soil); the pace's stance at
    half the width (gait_schedule.STANCE_WIDTH), its 30x rate weight and its 0.25 pyramid
    (walk_gains.GAIT_LEG_MPC) hold it: measured 5.000 m, tilt 3.12 and 1.79 deg, trunk height rms
    14.6 and 9.5 mm (2.96 and 3.11 deg, 16.2 and 12.3 mm with the pyramid circumscribing the cone).
    Without the three (the feet under the hips, eq. 11's rate weight, the 0.6 pyramid) it falls on
    both: on clayey soil at 2.0 s, on dry sand at 6.5 s, past the walk matrix's 3 deg from 3 s on
    (5.1 deg; with the square pyramid it fell at 2.75 and 1.75 s)."""
    import dataclasses

    from locosoil.diagrams.builders.walking import RunWalk, WalkPlan
    from locosoil.diagrams.experiments.walk_matrix import TARGET_TILT_DEG
    from locosoil.systems.locomotion import walk_gains

    walk, duration = WalkPlan("pace", 0.3, distance=5.0)
    r, logs = RunWalk(Scenario(terrain=soil, duration=duration), walk)
    assert not r.fell and r.distance_travelled > 4.9 and r.trunk_tilt_max_deg < 5.0, (r.failure, r.trunk_tilt_max_deg)
    # the stance feet land drawn in from the hips' 0.30 m to around half of it (Raibert's
    # capture-point term moves them by centimetres: on dry sand the front feet's medians read
    # 0.126 m, the rear ones' 0.194-0.198 m)
    t, cs, y = logs["times"], np.asarray(logs["contact_state"]), np.asarray(logs["state"])[5]
    walking = (t > 2.0) & (t < duration - 2.0)
    offsets = [np.abs(cs[8 * i + 6] - y)[walking & (np.asarray(logs["contact"])[i] > 0.5)] for i in range(4)]
    assert all(0.08 < np.median(o) < 0.22 for o in offsets), [np.median(o) for o in offsets]
    wide = dataclasses.replace(walk, gait=dataclasses.replace(walk.gait, stance_width=1.0))
    monkeypatch.setitem(walk_gains.GAIT_LEG_MPC, "pace", {"r_rate_factor": 1.0, "friction_cap": 1.0})
    r, _ = RunWalk(Scenario(terrain=soil, duration=7.0), wide)
    assert r.fell or r.trunk_tilt_max_deg > TARGET_TILT_DEG, r.trunk_tilt_max_deg


@pytest.mark.parametrize("text, message", [
    ("{soil: {K_N: 5.0}}", "soil.K_N does not apply to a bekker soil: allowed model, n, k_c"),
    ("{soil: {phi: 95}}", "soil.phi = 95.0 is out of range: allowed a finite value in [0, 90) (deg)"),
    ("{soil: {K_e: -1.0}}", "soil.K_e = -1.0 is out of range: allowed a finite value > 0 (Pa/m)"),
    ("{soil: {foot_radius: 2.0}}", "soil.foot_radius = 2.0 is out of range"),
    ("{soil: {model: clay}}", "soil.model = 'clay' is unknown: allowed spring_damper, bekker"),
])
def test_bad_bekker_fields_are_one_line(text, message, capsys):
    from locosoil.diagrams.cli.main import main

    assert main(["stand", "--terrain", "dry_sand", "--duration", "0.1", "--scenario-text", text]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 1 and message in err[0], err


def test_a_custom_bekker_soil_needs_its_five_fields(tmp_path, capsys):
    from locosoil.diagrams.cli.main import main

    f = tmp_path / "my_soil.yaml"
    f.write_text("model: bekker\nn: 1.0\nk_c: 0\nk_phi: 8.0e5\nc: 500\n")
    assert main(["stand", "--terrain", str(f), "--duration", "0.1"]) == 2
    err = capsys.readouterr().err.strip()
    assert f"terrain file {f}: soil.phi is missing" in err
    f.write_text("model: bekker\nn: 1.0\nk_c: 0\nk_phi: 8.0e5\nc: 500\nphi: 25\n")
    from locosoil.diagrams.scenario.soils import ResolveSoil

    soil = ResolveSoil(Scenario(terrain=str(f)))
    assert soil.name == "my_soil" and soil.k_phi == 8.0e5 and soil.K_e == 2e8


def test_terrains_json_lists_both_catalogues(tmp_path):
    import json

    from locosoil.diagrams.cli.main import main

    out = tmp_path / "t.json"
    assert main(["terrains", "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert set(d["bekker"]) == set(BEKKER_NAMES) and "sand" in d["spring_damper"]
    assert d["bekker"]["dry_sand"]["k_phi"] == pytest.approx(1528.43e3) and d["units"]["k_phi"] == "N/m^(n+2)"
