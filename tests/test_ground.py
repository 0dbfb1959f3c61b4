"""The ground: the height map and its compiled lookup, the soil kernels on a map (a slope is the flat
law in rotated coordinates), soil patches, the put-down and the stand on a slope, and bad maps."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from locosoil.diagrams.builders.stand import RunStand
from locosoil.diagrams.builders.station import MakeStation
from locosoil.diagrams.cli.main import main
from locosoil.diagrams.scenario.ground import Ground, GroundHeight, Patch, Slope
from locosoil.diagrams.scenario.schema import LoadScenario, Scenario
from locosoil.models.ground.height_map import BuildHeightMap, HeightMap
from locosoil.models.soils.terrains import terrain
from locosoil.systems.control.joint_pd_controller import StaticBalance
from locosoil.systems.soil.ground_frames import NoMap, ground_point
from locosoil.systems.soil.soil_kernel import soil_step

SLOPE_DEG = 15.0


def test_height_map_components_sum_in_closed_form():
    m = BuildHeightMap((-1.0, 3.0), (-1.0, 1.0), 0.02, slope=(10.0, 0.0, [0.5, 0.0], 1.0),
                       steps=[(2.0, 0.05), (2.5, -0.03)])
    t = math.tan(math.radians(10.0))
    # At nodes and between them (the slope is linear between its kinks, the interpolant exact there;
    # a step ramps across the cell before its edge).
    for x, z in ((0.0, 0.0), (0.5, 0.0), (1.013, t * 0.513), (1.5, t), (1.97, t), (1.99, t + 0.025), (2.0, t + 0.05), (2.7, t + 0.02)):
        assert m.height(x, 0.3) == pytest.approx(z, abs=1e-12)
    n = m.normal(1.0, 0.0)
    assert n == pytest.approx([-math.sin(math.radians(10.0)), 0.0, math.cos(math.radians(10.0))], abs=1e-12)
    assert m.height(9.0, 5.0) == pytest.approx(t + 0.02)  # beyond the grid: level at its edge
    rough = BuildHeightMap((-1.0, 1.0), (-1.0, 1.0), 0.02, rough=(0.02, 0.3, 3))
    assert np.abs(rough.z).max() == pytest.approx(0.02)  # the amplitude is the peak over the nodes
    assert np.all(rough.z == BuildHeightMap((-1.0, 1.0), (-1.0, 1.0), 0.02, rough=(0.02, 0.3, 3)).z)  # seeded
    user = HeightMap(np.array([[0.0, 1.0], [2.0, 3.0]]), (0.0, 0.0), 1.0)  # z = x + 2 y on [0, 1]^2
    g = BuildHeightMap((0.0, 1.0), (0.0, 1.0), 0.1, grid=user)
    assert g.height(0.35, 0.65) == pytest.approx(0.35 + 2 * 0.65, abs=1e-12)


def test_compiled_lookup_matches_the_height_map(rng):
    m = BuildHeightMap((-1.0, 2.0), (-1.0, 1.0), 0.05, slope=(12.0, 30.0, [0.0, 0.0], None), rough=(0.02, 0.3, 1))
    grid, meta = m.kernel_arrays()
    for x, y in rng.uniform([-1.5, -1.5], [2.5, 1.5], size=(200, 2)):  # outside the grid too
        z, *n = ground_point(grid, meta, x, y)
        assert z == pytest.approx(float(m.height(x, y)), abs=1e-12)
        assert n == pytest.approx(m.normal(x, y), abs=1e-12)
    assert ground_point(*NoMap()[:2], 0.3, -0.2) == (0.0, 0.0, 0.0, 1.0)


def _StandingKernelInputs(ground=None):
    """The paper robot standing on sand a little in the soil and moving: the kernel's inputs."""
    station, _ = MakeStation(Scenario(terrain="sand", ground=ground), allow_height_map=True)
    plant, soil = station.GetSubsystemByName("plant"), station.GetSubsystemByName("soil")
    ctx = station.CreateDefaultContext()
    u = StaticBalance(plant, plant.CreateDefaultContext())[0]
    station.GetInputPort("actuation").FixValue(ctx, u)
    pc = plant.GetMyMutableContextFromRoot(ctx)
    x = plant.GetPositionsAndVelocities(pc)
    x[6] -= 2e-4  # 0.2 mm into the soil
    plant.SetPositionsAndVelocities(pc, x)
    Simulator(station, ctx).Initialize()
    sc = soil.GetMyContextFromRoot(ctx)
    anchors = sc.get_discrete_state(soil._anchor_index).CopyToVector()
    anchors[0:2] += [3e-6, -2e-6]  # a sheared foot
    x[25:] = np.random.default_rng(4).normal(0.0, 0.01, 24)  # moving, every foot
    mob = soil.CalcMobility(x)
    return soil, x, u, anchors, mob


def _Run(soil, x, u, anchors, mob, args=None, entry=(-1.0,) * 4):
    out, slipping, tau = np.zeros((4, 9)), np.zeros(4, np.bool_), np.zeros(24)
    anchors_out, depth, entry_out = np.zeros(12), np.zeros((4, 2)), np.zeros(4)
    soil_step(x, 25, u, anchors, np.array(entry, float), *(args or soil._kernel_args), 5e-4, True, mob, out, slipping,
              tau, anchors_out, entry_out, depth)
    return out, slipping, tau, anchors_out, depth, entry_out


def _Rotated(x, anchors, mob, R):
    """The state, anchors and mobility terms of the same robot turned by R about the world origin."""
    from pydrake.common.eigen_geometry import Quaternion
    from pydrake.math import RotationMatrix

    y = x.copy()
    q = RotationMatrix(R) @ RotationMatrix(Quaternion(x[0:4] / np.linalg.norm(x[0:4])))
    y[0:4] = q.ToQuaternion().wxyz()
    y[4:7] = R @ x[4:7]
    y[25:28], y[28:31] = R @ x[25:28], R @ x[28:31]  # w_WB, v_WB (world)
    a = anchors.copy()
    for i in range(4):
        a[3 * i:3 * i + 2] = (R @ [anchors[3 * i], anchors[3 * i + 1], 0.0])[0:2]
    Rb = np.kron(np.eye(4), R)
    na = 18
    m = mob.copy()
    W = mob[1:145].reshape(12, 12)
    m[1:145] = (Rb @ W @ Rb.T).ravel()
    m[145:145 + 12 * na] = (Rb @ mob[145:145 + 12 * na].reshape(12, na)).ravel()
    m[145 + 12 * na:157 + 12 * na] = Rb @ mob[145 + 12 * na:157 + 12 * na]
    return y, a, m


def test_the_kernel_on_a_slope_is_the_flat_kernel_in_rotated_coordinates():
    """A plane through the origin at 15 deg and the standing robot turned onto it: the same forces,
    turned, to 1e-9 (relative to the load), the same depths, slips, anchors and J^T f."""
    soil, x, u, anchors, mob = _StandingKernelInputs()
    flat = _Run(soil, x, u, anchors, mob)
    th = math.radians(SLOPE_DEG)
    R = np.array([[math.cos(th), 0.0, -math.sin(th)], [0.0, 1.0, 0.0], [math.sin(th), 0.0, math.cos(th)]])
    # R e_x = (cos, 0, sin) lies in the plane z = tan(th) x, R e_z = (-sin, 0, cos) is its normal
    plane = HeightMap(np.array([[-3.0, 3.0], [-3.0, 3.0]]) * math.tan(th), (-3.0, -3.0), 6.0)
    chain, qi, vi, laws, rects, _, _ = soil._kernel_args
    y, a, m = _Rotated(x, anchors, mob, R)
    sloped = _Run(soil, y, u, a, m, (chain, qi, vi, laws, rects, *plane.kernel_arrays()))
    scale = np.abs(flat[0][:, 0:3]).max()
    assert scale > 50.0  # loaded feet
    assert np.abs(sloped[0][:, 0:3] - flat[0][:, 0:3] @ R.T).max() <= 1e-9 * scale
    assert np.abs(sloped[4] - flat[4]).max() <= 1e-12  # d, d_dot along the normal
    assert np.all(sloped[1] == flat[1])
    for i in range(4):
        assert sloped[3][3 * i:3 * i + 2] == pytest.approx((R @ [*flat[3][3 * i:3 * i + 2], 0.0])[0:2], abs=1e-12)
    tau_f, tau_s = flat[2], sloped[2]
    assert np.abs(tau_s[0:3] - R @ tau_f[0:3]).max() <= 1e-9 * scale
    assert np.abs(tau_s[3:6] - R @ tau_f[3:6]).max() <= 1e-9 * scale
    assert np.abs(tau_s[6:] - tau_f[6:]).max() <= 1e-9 * scale


def test_a_flat_map_is_no_map():
    soil, x, u, anchors, mob = _StandingKernelInputs()
    chain, qi, vi, laws, rects, _, _ = soil._kernel_args
    plain = _Run(soil, x, u, anchors, mob)
    mapped = _Run(soil, x, u, anchors, mob, (chain, qi, vi, laws, rects,
                                             *HeightMap(np.zeros((3, 3)), (-2.0, -2.0), 2.0).kernel_arrays()))
    for p, q in zip(plain, mapped):
        assert np.abs(np.asarray(q, float) - np.asarray(p, float)).max() <= 1e-9


def test_each_foot_meets_its_patch_soil():
    """Rear feet on a loose clay patch, front feet on the terrain's sand: each at the closed-form
    sinkage of its own load on its own soil (1 %: the paper's own test of the law's statics)."""
    s = Scenario(terrain="sand", duration=0.5, ground=Ground(patches=[Patch(soil="loose_clay", x=[-2.0, -0.1],
                                                                           y=[-2.0, 2.0])]))
    r = RunStand(s)
    assert r.foot_soil == {"front_left": "sand", "front_right": "sand", "rear_left": "loose_clay",
                           "rear_right": "loose_clay"}
    for leg, d in r.sinkage.items():
        assert d == pytest.approx(r.sinkage_analytic[leg], rel=0.01)
    clay, sand = terrain("loose_clay"), terrain("sand")
    assert r.sinkage["rear_left"] == pytest.approx(r.foot_load["rear_left"] / clay.K_N, rel=0.01)
    assert r.sinkage["front_left"] == pytest.approx(r.foot_load["front_left"] / sand.K_N, rel=0.01)


def test_a_foot_keeps_the_soil_it_entered_across_a_patch_edge():
    """A foot in the soil keeps the law of the soil it entered while it stays in, whatever patch
    its point is over (a stance foot sliding over an edge is still in its own hole): the kernel
    over a gravel patch, on feet that entered the sand, is the sand-only kernel to the bit; feet
    that enter there take the gravel's; a foot out of the soil forgets its entry."""
    gravel = Ground(patches=[Patch(soil="gravel", x=[-5.0, 5.0], y=[-5.0, 5.0])])
    soil, x, u, anchors, mob = _StandingKernelInputs(gravel)
    chain, qi, vi, laws, rects, grid, meta = soil._kernel_args
    one = NoMap()[2]
    sand_only, gravel_only = [(chain, qi, vi, laws[[k]], one, grid, meta) for k in (0, 1)]
    kept = _Run(soil, x, u, anchors, mob, entry=(0.0,) * 4)
    assert np.all(kept[4][:, 0] > 0.0) and list(kept[5]) == [0.0] * 4  # in the soil, entered the sand
    for p, q in zip(kept[:5], _Run(soil, x, u, anchors, mob, sand_only)[:5]):
        assert np.array_equal(np.asarray(p), np.asarray(q))
    entering = _Run(soil, x, u, anchors, mob)
    assert list(entering[5]) == [1.0] * 4
    for p, q in zip(entering[:5], _Run(soil, x, u, anchors, mob, gravel_only)[:5]):
        assert np.array_equal(np.asarray(p), np.asarray(q))
    assert np.abs(kept[0][:, 2] - entering[0][:, 2]).max() > 1.0  # N: the two laws differ here
    lifted = x.copy()
    lifted[6] += 0.05  # every foot out of the soil
    assert list(_Run(soil, lifted, u, anchors, soil.CalcMobility(lifted), entry=(0.0,) * 4)[5]) == [-1.0] * 4


@pytest.mark.parametrize("soil", ["sand", "loose_clay"])
def test_standing_on_a_15_degree_slope(soil):
    """The issue's target, for 2 s (the note gives 5 s): foot slip <= 2 mm, the static sinkage along
    the normal within 1 % of the closed form of each foot's normal load, the trunk in the slope's
    own attitude (within 0.1 deg: the put-down starts it there, the legs reaching the ground under
    the hips)."""
    ground = Ground(height=GroundHeight(slope=Slope(grade_deg=SLOPE_DEG, start=[-3.0, 0.0])))
    r = RunStand(Scenario(terrain=soil, duration=2.0, ground=ground))
    assert r.success, r.failure
    assert r.foot_slip_max <= 2e-3
    for leg, d in r.sinkage.items():
        assert d == pytest.approx(r.sinkage_analytic[leg], rel=0.01)
    assert r.trunk_tilt_max_deg <= 0.1
    loads = r.foot_load  # the legs stand along gravity (the put-down): the centre of mass stays over the
    assert 1.0 < loads["rear_left"] / loads["front_left"] < 1.5  # feet (legs normal to the slope: 3x)


GROUND_BAD = [
    ("height: {steps: [{rise: 0.05}]}", "ground.height.steps[0].x is missing"),
    ("patches: [{soil: mud, x: [0, 1], y: [0, 1]}]", "ground.patches[0]: soil = 'mud'"),
    ("patches: [{soil: sand, x: [1, 1], y: [0, 1]}]", "ground.patches[0].x"),
    ("patches: [{soil: sand, x: [0, 1], y: [2, 1]}]", "ground.patches[0].y"),
    ("patches: [{x: [0, 1], y: [0, 1]}]", "ground.patches[0].soil is missing"),
    ("height: {grid: {file: nothere.npy}}", "does not exist"),
    ("height: {grid: {file: flat.npy}}", "has shape (3,)"),
    ("height: {slope: {grade: 3}}", "height.slope.grade is an unknown ground field"),
    ("height: {slope: {grade_deg: 50}}", "ground.height.slope.grade_deg"),
    ("height: {rough: {amplitude: -0.1}}", "ground.height.rough.amplitude"),
    ("resolution: 0.0001", "ground.resolution"),
    ("extent_x: [3, 1]", "ground.extent_x"),
]


@pytest.mark.parametrize("text, message", GROUND_BAD, ids=[f"{i:02d}" for i in range(len(GROUND_BAD))])
def test_a_bad_ground_is_one_line(text, message, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    np.save(tmp_path / "flat.npy", np.zeros(3))
    (tmp_path / "g.yaml").write_text(text + "\n")
    code = main(["stand", "--duration", "0.1", "--ground", str(tmp_path / "g.yaml")])
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1, lines
    assert message in lines[0] and lines[0].startswith("locosoil: error: ")


def test_ground_in_the_scenario_text_and_a_height_map_refused_where_controllers_assume_flat():
    from locosoil.models.errors import ParameterError

    s = LoadScenario(scenario_text="{ground: {height: {slope: {grade_deg: 5.0}}, patches: "
                                   "[{soil: gravel, x: [1, 2], y: [-1, 1]}]}}")
    assert s.ground.height.slope.grade_deg == 5.0 and s.ground.patches[0].soil == "gravel"
    with pytest.raises(ParameterError, match="ground.height with a station whose controllers assume flat"):
        MakeStation(s)  # a caller that does not say its controllers read the map


def test_reaching_on_a_10_degree_slope():
    """The reach loop on a slope: the leg MPC holds the put-down's pose (in the slope's plane), its
    sinkage below the map; Table III's 1 mm bar, the tilt from the ground's attitude."""
    from locosoil.diagrams.builders.closed_loop import RunReach

    ground = Ground(height=GroundHeight(slope=Slope(grade_deg=10.0, start=[-3.0, 0.0])))
    r, _ = RunReach(Scenario(terrain="sand", duration=3.0, target=[1.0, 0.2, 1.75], ground=ground))
    assert r.success and max(r.error_abs) < 1e-3 and r.trunk_tilt_max_deg < 0.5


def test_patches_of_both_soil_families_stand_each_foot_on_its_own_law():
    """Sand (spring-damper) under the front feet, dry sand (Bekker) under the rear: two soil systems,
    one per family; each foot at its own soil's closed-form sinkage (1 %)."""
    s = Scenario(terrain="sand", duration=0.5, ground=Ground(patches=[Patch(soil="dry_sand", x=[-2.0, -0.1],
                                                                           y=[-2.0, 2.0])]))
    r = RunStand(s)
    assert r.success, r.failure
    assert r.foot_soil["rear_left"] == "dry_sand" and r.foot_soil["front_left"] == "sand"
    for leg, d in r.sinkage.items():
        assert d == pytest.approx(r.sinkage_analytic[leg], rel=0.01)
    assert r.sinkage["rear_left"] > 100 * r.sinkage["front_left"]  # cm in dry sand, um in sand


def test_the_courses_load_and_their_routes_add_up():
    from locosoil.diagrams.experiments.courses import ACCEL_TIME, RoutePlan
    from locosoil.diagrams.scenario.courses import LoadCourses

    courses = LoadCourses()
    assert {"sand_slope", "clay_steps", "rough_gravel", "transition"} <= set(courses)
    walk, total, legs = RoutePlan(courses["sand_slope"])
    assert [g.speed for g in walk.command.segments] == [0.4, -0.4]
    for (t0, t1, v), leg in zip(legs, courses["sand_slope"].legs):
        assert (t1 - t0) * v == pytest.approx(leg.distance)  # the plateau's area is the leg's distance
    assert total > legs[-1][1] + ACCEL_TIME


def test_a_bad_course_is_one_line(tmp_path):
    from locosoil.diagrams.scenario.courses import LoadCourses
    from locosoil.models.errors import ParameterError

    f = tmp_path / "courses.yaml"
    f.write_text("c: {terrain: sand, legs: [{speed: 0.3, distanse: 2}]}\n")
    with pytest.raises(ParameterError, match=r"legs\[0\]\.distanse"):
        LoadCourses(f)
    f.write_text("c: {terrain: sand, legs: []}\n")
    with pytest.raises(ParameterError, match="legs is empty"):
        LoadCourses(f)


def test_a_step_over_swing_lifts_before_it_travels():
    """Its ends are the lift-off and the foothold at rest; it is at its apex over the middle; its
    velocity and acceleration are the position's derivatives (finite differences); by a fifth of the
    swing it has risen 63 % of the way and not yet moved (the bump would have risen 26 %)."""
    from locosoil.systems.locomotion.gait_schedule import StepOverTrajectory

    tr = StepOverTrajectory((0.0, 0.0, 0.0), (0.2, 0.0, 0.05), 1.0, 1.3, 0.13)
    p0, v0, _ = tr.at(1.0)
    p1, v1, _ = tr.at(1.3)
    assert p0 == pytest.approx([0, 0, 0]) and p1 == pytest.approx([0.2, 0, 0.05])
    assert v0 == pytest.approx([0, 0, 0]) and v1 == pytest.approx([0, 0, 0])
    assert tr.at(1.15)[0][2] == pytest.approx(0.13)
    p, _, _ = tr.at(1.06)
    assert p[2] > 0.6 * 0.13 and p[0] < 1e-9
    for t in np.linspace(1.01, 1.29, 15):
        e = 1e-6
        (pa, va, _), (pb, vb, _), (_, v, a) = tr.at(t - e), tr.at(t + e), tr.at(t)
        assert (pb - pa) / (2 * e) == pytest.approx(v, abs=1e-5)
        assert (vb - va) / (2 * e) == pytest.approx(a, abs=1e-3)


def test_a_foothold_is_kept_off_an_edge_on_the_side_it_took():
    from locosoil.systems.sensing.terrain_view import clear_foothold, steepest

    m = BuildHeightMap((-1.0, 3.0), (-1.0, 1.0), 0.02, steps=[(1.0, 0.05)])
    xy, side = clear_foothold(m, np.array([0.97, 0.0]), (1.0, 0.0))  # nearer clear ground behind
    assert side == -1.0 and xy[0] <= 0.98 - 0.06 + 1e-9  # back before the edge, 6 cm clear of it
    assert steepest(m, xy - [0.06, 0.0], xy + [0.06, 0.0]) <= 1.0
    xy2, side2 = clear_foothold(m, np.array([1.03, 0.0]), (1.0, 0.0), side=-1.0)  # the capture point moved on
    assert side2 == -1.0 and xy2[0] < 0.98  # still before the edge: no jump across it mid-swing
    assert clear_foothold(m, np.array([0.5, 0.0]), (1.0, 0.0)) [0] == pytest.approx([0.5, 0.0])


def test_the_leg_mpcs_friction_pyramid_is_in_the_grounds_frame():
    """On flat ground the rows are the world pyramid's ([+-1, +-1, -mu]) exactly; on any slope they
    are those rows rotated into the ground's frame [t_1 t_2 n] (to 1e-15), so a force at mu along a
    local tangent lies on the boundary. The pyramid lies inside Coulomb's cone: every force it
    admits has |f_t| <= mu f_n, and it reaches the cone along both tangents. On a 10 deg slope the
    world pyramid accepts f_x = 0.6 f_z uphill, a local ratio of 0.86 against mu 0.8: before, the
    feet slid 29-35 mm a stance trotting up it (the next test; 2.7 mm since)."""
    from locosoil.systems.control.leg_model import friction_pyramid

    mu = 0.8
    assert np.array_equal(friction_pyramid(mu), [[1, 1, -mu], [1, -1, -mu], [-1, 1, -mu], [-1, -1, -mu]])
    rng = np.random.default_rng(3)
    for _ in range(2000):  # inside the cone: the admitted tangential force's norm is at most mu f_n
        f = np.array([*rng.uniform(-1.0, 1.0, 2), 1.0])
        if np.all(friction_pyramid(mu) @ f <= 0.0):
            assert math.hypot(f[0], f[1]) <= mu * f[2] + 1e-15
    for t in ([mu, 0.0, 1.0], [0.0, -mu, 1.0]):  # on the cone along each tangent
        assert (friction_pyramid(mu) @ t).max() == pytest.approx(0.0, abs=1e-15)
    assert (friction_pyramid(mu) @ [mu / 2 ** 0.5, mu / 2 ** 0.5, 1.0]).max() > 0.0  # the cone's diagonal: outside
    for grad in ((math.tan(math.radians(10.0)), 0.0), (0.1, -0.25)):
        rows = friction_pyramid(mu, grad)
        n = np.array([-grad[0], -grad[1], 1.0]) / np.linalg.norm([grad[0], grad[1], 1.0])
        t1 = np.cross([0.0, 1.0, 0.0], n)
        t1 /= np.linalg.norm(t1)
        R = np.column_stack([t1, np.cross(n, t1), n])  # ground frame in world
        assert np.allclose(rows, friction_pyramid(mu) @ R.T, atol=1e-15)
        assert rows[0] @ (R @ [mu, 0.0, 1.0]) == pytest.approx(0.0, abs=1e-15)
    slope = friction_pyramid(mu, (math.tan(math.radians(10.0)), 0.0))
    f = np.array([0.6, 0.0, 1.0])  # world: uphill push at 0.6 of the vertical
    assert np.all(friction_pyramid(0.8) @ f <= 0.0) and (slope @ f).max() > 0.0


@pytest.mark.slow
def test_trotting_up_a_10_degree_sand_slope():
    """2 m at 0.4 m/s over a 10 deg sand slope 1.2 m long, stopping on its level top (the course
    walks 4 m each way; the note has its figures; a stop on the slope itself is the note's open
    case): no fall, speed within 10 %, the trunk within 3 deg of the ground's attitude, slip <= 30 mm."""
    from locosoil.diagrams.builders.walking import RunWalk, WalkPlan

    walk, total = WalkPlan("trot", 0.4, distance=2.0)
    s = Scenario(terrain="sand", duration=total,
                 ground=Ground(height=GroundHeight(slope=Slope(grade_deg=10.0, start=[0.3, 0.0], length=1.2))))
    r, logs = RunWalk(s, walk)
    assert not r.fell and r.success, r.failure
    assert abs(r.speed_error) <= 0.10 and r.trunk_tilt_max_deg <= 3.0 and r.foot_slip_max <= 0.03
    assert logs["state"][6, -1] - logs["state"][6, 0] == pytest.approx(math.tan(math.radians(10.0)) * 1.2, abs=0.01)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["transition", "clay_steps"])
def test_a_course_meets_its_targets(name):
    """Scenario regression of the two hardest courses, ideal robot, one controller configuration
    (experiments/courses.py, COURSE_FRICTION): no fall; every leg's and every crossed region's
    speed within 10 %; on the steps, no swing foot striking an edge (measured: 0 of 0; 17 before the
    step-over swing); the transition crosses all four soils (dry sand last: with the fixed soil model
    it fell at the default pyramid of 0.6 and crossed at 0.35, 1.68 m at +3.6 %). It fell at 18.5 s
    before a foot kept the soil it entered (a rear foot 25 mm deep in the dry sand slid back over
    x = 6.5 m into the gravel, whose law took the whole depth: ground_frames.keep_entry_soil). Both
    run the default, the learnt soil (adapt on): the transition fell settling in the dry sand after
    the stop, at 21.75 s, before the leg MPC's sinkage bound rose to a foot's measured depth (a foot
    60-95 mm deep under a learnt soft law left no feasible plan: 25 fallbacks, the trunk dropped
    16 cm; measured since: 0 fallbacks, 1.71 m of dry sand at +3.8 %, tilt 1.3 deg)."""
    from locosoil.diagrams.experiments.courses import RunCourse

    d, _ = RunCourse(name)
    assert not d["fell"] and d["meets_targets"], d["failure"]
    assert all(abs(g["speed_error"]) <= 0.10 for g in d["legs"])
    if name == "transition":
        assert [g["soil"] for g in d["regions"]] == ["sand", "loose_clay", "gravel", "dry_sand"]
        assert all(g["distance"] > 1.0 and abs(g["speed_error"]) <= 0.10 for g in d["regions"])
    else:
        assert d["edge_strikes"] == 0
