"""The soil estimator (systems/estimation): its regressions on closed-form data, the rule by which
the leg MPC takes an estimate, and the estimator in the walking loop against the soil's truth."""

import numpy as np
import pytest

from locosoil.systems.estimation.soil_regression import (RegressionParams, initial_normal, normal_estimate,
                                                         update_normal)
from locosoil.systems.estimation.traction_fit import (SHEAR_K, TractionParams, initial_traction, shear_fit,
                                                      traction_estimate, update_traction)
from locosoil.systems.soil.soil_estimate import ESTIMATE_SIZE, F, FIELDS_PER_FOOT, FromEstimate
from locosoil.systems.soil.soil_law import SoilLaw, normal_force

H = 0.0005  # s, the estimator's sample period (the plant step)


def _stance(law: SoilLaw, depth: float, T: float = 0.2):
    """One stance's (d, d_dot, f_n) samples: the depth rises to `depth` and back (sin^2), the force
    the law's (eq. 3 / 4) on the branch the rate picks."""
    t = np.arange(0.0, T, H)
    d = depth * np.sin(np.pi * t / T) ** 2
    v = np.gradient(d, H)
    return d, v, np.array([normal_force(law, di, vi) for di, vi in zip(d, v)])


def _fit(stances, params=RegressionParams()):
    """Runs the bank over the stances' samples (one foot); returns normal_estimate's figures."""
    theta, R, z, J, N = initial_normal(1, params.p0)
    for d, v, f in stances:
        for di, vi, fi in zip(d, v, f):
            if fi > params.min_force and di > 0:
                theta, R, z, J, N = update_normal(theta, R, z, J, N, np.array([True]), [di], [vi], [fi], params)
    return {k: float(v[0]) for k, v in normal_estimate(theta, R, J, N, params).items()}


SAND = SoilLaw(K_N=9.1e6, damping=9e3, n=1.0, nonlinear=False, K_H=6.9e6, B_H=7.9e3, mu=0.8)


def test_the_linear_law_is_recovered_exactly_from_its_own_samples():
    """Noise-free samples of eq. 3: the linear candidate fits them exactly, but for the prior's
    information 1 / p0 (measured 3e-8 on K, 3e-6 on the damper, the less excited; bound 1e-5)."""
    e = _fit([_stance(SAND, 2e-5)] * 3)
    assert e["nonlinear"] == 0.0 and e["n"] == 1.0 and e["valid"] == 1.0
    assert e["K"] == pytest.approx(9.1e6, rel=1e-5) and e["damping"] == pytest.approx(9e3, rel=1e-5)


@pytest.mark.parametrize("n", [0.8, 1.37, 2.05])
def test_the_nonlinear_exponent_between_grid_points_is_interpolated(n):
    """Eq. 4 with an exponent off the candidates' grid (step 0.05): n within 0.01 (a parabola through
    three residuals) and K, lambda within 5 % (ln K interpolated at n; at 6 mm an error of 0.01 in
    n is 5 % in K); the issue's targets are 0.1 and 10 %."""
    law = SoilLaw(K_N=3.4e5, damping=1.8e3 / 6e-3**n, n=n, nonlinear=True, K_H=2.6e5, B_H=1.5e3, mu=0.8)
    e = _fit([_stance(law, 6e-3)] * 3)
    assert e["nonlinear"] == 1.0
    assert abs(e["n"] - n) <= 0.01
    assert e["K"] == pytest.approx(3.4e5, rel=0.05) and e["damping"] == pytest.approx(law.damping, rel=0.05)
    assert 0.0 < e["sd_n"] < 0.1  # the parabola's curvature gives a spread, below the grid step


def test_wongs_lowest_exponent_is_inside_the_grid_and_one_beyond_it_is_no_estimate():
    """n = 0.5 (Wong's clayey soil, the lowest of his Table 2.3) lies inside the grid: recovered
    within 0.01 and valid. Eq. 4 data with n = 3.0, beyond the grid's top (2.5): the best law is at
    the edge, whose residuals may still fall beyond it, so n is not resolved (sd_n infinite) and
    the law is not valid (the leg MPC keeps its prior). Before, the edge's law was taken as valid
    with sd_n = 0: on the clayey soil a pace's front feet read n = 2.5, K_N 1.4e10 N/m^n, and the
    leg MPC took them."""
    for n, ok in ((0.5, True), (3.0, False)):
        law = SoilLaw(K_N=3.4e5 * 6e-3 ** (1.0 - n), damping=1.8e3 / 6e-3**n, n=n, nonlinear=True,
                      K_H=2.6e5, B_H=1.5e3, mu=0.8)
        e = _fit([_stance(law, 6e-3)] * 3)
        assert e["nonlinear"] == 1.0
        if ok:
            assert abs(e["n"] - n) <= 0.01 and e["valid"] == 1.0 and 0.0 < e["sd_n"] < 0.1
        else:
            assert e["n"] == 2.5 and e["sd_n"] == np.inf and e["valid"] == 0.0


def test_a_stiff_linear_soil_with_noisy_forces_keeps_the_linear_law():
    """Eq. 3 at 1.6 um of sinkage (gravel x 10: K_N 2.3e8 N/m), the forces with 2 % noise (the
    force observer's scale), 10 seeds: by least residual alone (`parsimony` 1.0, as before) eq. 4's
    extra parameter fits the noise in 5 of them (n ~ 1.002, its damper in other units); eq. 4 must
    beat eq. 3's residual by the parsimony share (0.7), so the law stays eq. 3 in all 10 and K_N
    within 1 % (measured 0.22 %)."""
    law = SoilLaw(K_N=2.3e8, damping=4.4e4, n=1.0, nonlinear=False, K_H=1.7e8, B_H=3.8e4, mu=0.8)
    chosen_alone = 0
    for seed in range(10):
        rng = np.random.default_rng(seed)
        stances = []
        for _ in range(3):
            d, v, f = _stance(law, 1.6e-6)
            stances.append((d, v, f * (1.0 + 0.02 * rng.standard_normal(len(f)))))
        e = _fit(stances)
        assert e["nonlinear"] == 0.0 and e["n"] == 1.0 and e["valid"] == 1.0
        assert e["K"] == pytest.approx(2.3e8, rel=0.01)
        chosen_alone += int(_fit(stances, RegressionParams(parsimony=1.0))["nonlinear"])
    assert chosen_alone == 5


def test_a_put_down_transient_does_not_decide_the_law():
    """A handful of samples that no candidate explains (170 N at 15 um, a put-down's first
    milliseconds) before clean eq. 4 data: the residual cap keeps the law's choice right."""
    law = SoilLaw(K_N=3.4e5, damping=1e6, n=1.5, nonlinear=True, K_H=2.6e5, B_H=1.5e3, mu=0.8)
    junk = (np.full(6, 1.5e-5), np.zeros(6), np.full(6, 170.0))
    e = _fit([junk] + [_stance(law, 6e-3)] * 3)
    assert e["nonlinear"] == 1.0 and abs(e["n"] - 1.5) < 0.02 and e["K"] == pytest.approx(3.4e5, rel=0.02)


def test_directional_forgetting_keeps_what_the_data_stop_exciting():
    """After a stance, 4000 samples at rest (d_dot = 0 excites only K): the damper's variance does
    not grow (scalar forgetting would multiply it by 1 / 0.995^4000 = 5e8: wind-up); and a
    stiffness change at rest is followed (K within 0.1 %)."""
    p = RegressionParams()
    theta, R, z, J, N = initial_normal(1, p.p0)
    d, v, f = _stance(SAND, 2e-5)
    for di, vi, fi in zip(d, v, f):
        if fi > p.min_force:
            theta, R, z, J, N = update_normal(theta, R, z, J, N, np.array([True]), [di], [vi], [fi], p)
    var0 = np.linalg.inv(R[0, 0])[1, 1]  # the damper's variance (over sigma^2)
    rest = (theta.copy(), R.copy(), z.copy(), J.copy(), N.copy())
    for _ in range(4000):  # at rest on the same soil
        theta, R, z, J, N = update_normal(theta, R, z, J, N, np.array([True]), [2e-5], [0.0], [9.1e6 * 2e-5], p)
    assert np.linalg.inv(R[0, 0])[1, 1] <= var0 * (1.0 + 1e-9)
    theta, R, z, J, N = rest
    for _ in range(4000):  # at rest on a soil twice as stiff
        theta, R, z, J, N = update_normal(theta, R, z, J, N, np.array([True]), [2e-5], [0.0], [2 * 9.1e6 * 2e-5], p)
    assert normal_estimate(theta, R, J, N, p)["K"][0] == pytest.approx(2 * 9.1e6, rel=1e-3)


def test_an_outlier_is_taken_at_the_huber_limit():
    """One sample at ten times the law's force (a hard impact) moves K by under 1 %."""
    d, v, f = _stance(SAND, 2e-5)
    f = f.copy()
    f[len(f) // 2] *= 10.0
    e = _fit([_stance(SAND, 2e-5), (d, v, f)])
    assert e["K"] == pytest.approx(9.1e6, rel=0.01)


def _traction(samples, params=TractionParams()):
    """samples: per stance, a list of (f_n, f_t, speed, x) of one foot; each stance ends with a lift."""
    s = initial_traction(1)
    for stance in samples:
        for f_n, f_t, speed, x in stance:
            s = update_traction(s, [True], [f_n > 50.0], [f_n], [f_t], [speed], np.array([[x, 0.0]]), params)
        s = update_traction(s, [False], [False], [0.0], [0.0], [0.0], np.zeros((1, 2)), params)
    return s


def test_a_sliding_foot_measures_mu_and_a_holding_one_bounds_it():
    """Coulomb: a foot that slides at |f_t| = 0.4 f_n gives mu = 0.4, a value; one that holds with
    ratios up to 0.55 on a soil of mu 0.8 gives 0.55, a lower bound (correct: below 0.8)."""
    slide = [[(300.0, 0.4 * 300.0, 0.05, 0.001 * k) for k in range(20)]]
    mu, bound = traction_estimate(_traction(slide), TractionParams())[:2]
    assert mu[0] == pytest.approx(0.4) and not bound[0]
    hold = [[(300.0, r * 300.0, 0.0, 0.0) for r in np.concatenate([np.linspace(0.0, 0.55, 40), [0.55] * 3])]]
    mu, bound = traction_estimate(_traction(hold), TractionParams())[:2]
    assert mu[0] == pytest.approx(0.55) and bound[0]


def test_a_slide_below_the_held_ratio_is_no_measurement():
    """A foot that moved at ratio 0.03 (a put-down settling) and held 0.5 later: not a Coulomb
    slide, so 0.5 stays a lower bound; a one-sample spike of the ratio is filtered out."""
    stance = [(300.0, 9.0, 0.05, 0.0)] * 5 + [(300.0, 150.0, 0.0, 0.0)] * 10
    stance[8] = (300.0, 600.0, 0.0, 0.0)  # a spike of the force observer: 2.0 for one sample
    mu, bound = traction_estimate(_traction([stance]), TractionParams())[:2]
    assert mu[0] == pytest.approx(0.5) and bound[0]


def test_a_foot_flagged_down_above_the_ground_is_no_slide():
    """A foot flagged in stance while still 8 mm above the ground it sees, moving 15 mm at
    0.3 m/s with its observer reading 300 N at ratio 0.5 (the swing's reach and its own inertia,
    not the ground), then landing and holding ratios up to 0.5: the touchdown point is where it
    entered the ground and the airborne samples are no ratios, so 0.5 stays a lower bound. The same
    samples all in the ground are a slide of 15 mm past `usable_slip` at 0.5: a value (measured on
    a trot on sand before the rule: a rear foot's mu read 0.53 against sand's 0.8)."""
    p = TractionParams()

    def run(airborne_in_ground):
        s = initial_traction(1)
        for k in range(16):  # in the air: 1 mm a sample
            s = update_traction(s, [True], [True], [300.0], [150.0], [0.3], np.array([[1e-3 * k, 0.0]]), p,
                                in_ground=[airborne_in_ground])
        for _ in range(20):  # landed at 15 mm, holding
            s = update_traction(s, [True], [True], [300.0], [150.0], [0.0], np.array([[0.015, 0.0]]), p,
                                in_ground=[True])
        return traction_estimate(update_traction(s, [False], [False], [0.0], [0.0], [0.0], np.zeros((1, 2)), p), p)

    mu, bound = run(False)[:2]
    assert mu[0] == pytest.approx(0.5) and bound[0]
    mu, bound = run(True)[:2]
    assert mu[0] == pytest.approx(0.5) and not bound[0]


def test_a_softer_soil_is_seen_within_three_stances():
    """mu 0.8 for five stances, then 0.4: the estimate is 0.4 from the third stance on the new soil
    (the current one and STANCES_KEPT = 2 kept)."""
    s, p = initial_traction(1), TractionParams()
    history = []
    for k in range(8):
        mu_true = 0.8 if k < 5 else 0.4
        for _ in range(20):
            s = update_traction(s, [True], [True], [300.0], [mu_true * 300.0], [0.05], np.zeros((1, 2)), p)
        history.append(traction_estimate(s, p)[0][0])
        s = update_traction(s, [False], [False], [0.0], [0.0], [0.0], np.zeros((1, 2)), p)
    assert history[4] == pytest.approx(0.8) and history[5] == pytest.approx(0.8)
    assert history[7] == pytest.approx(0.4)


def test_the_shear_fit_recovers_a_janosi_hanamoto_curve():
    """Sliding samples on |f_t| = (A c + f_n tan(phi)) (1 - exp(-j / K_j)) with K_j on the grid:
    the fit returns A c, tan(phi) and K_j exactly."""
    Ac, tan_phi, K_j = 20.0, 0.5, SHEAR_K[5]
    stance = []
    for k, j in enumerate(np.linspace(0.0, 0.04, 60)):  # j from the touchdown point
        f_n = 250.0 + 100.0 * np.sin(k / 7.0)
        stance.append((f_n, (Ac + f_n * tan_phi) * (1.0 - np.exp(-j / K_j)), 0.05, j))
    ac, tp, K = shear_fit(_traction([stance]), TractionParams())
    assert ac[0] == pytest.approx(Ac, rel=1e-4) and tp[0] == pytest.approx(tan_phi, rel=1e-4) and K[0] == K_j


def _row(**fields):
    row = np.zeros(FIELDS_PER_FOOT)
    for k, v in fields.items():
        row[F[k]] = v
    return row


def test_the_mpc_takes_a_valid_law_and_a_measured_friction_only():
    prior = SAND
    law, mu = FromEstimate(_row(K_N=3.4e5, damping=1.8e3, n=1.0, normal_valid=1, mu=0.4, mu_is_bound=0), prior, 0.6)
    assert law.K_N == 3.4e5 and law.damping == 1.8e3 and mu == pytest.approx(0.85 * 0.4)
    law, mu = FromEstimate(_row(K_N=3.4e5, normal_valid=1, mu=0.3, mu_is_bound=1), prior, 0.6)
    assert law.K_N == 3.4e5 and mu == 0.6  # a bound: the prior's friction
    law, mu = FromEstimate(_row(K_N=3.4e5, normal_valid=0, mu=0.3, mu_is_bound=0), prior, 0.6)
    assert law is prior and mu == 0.6  # no valid law: neither the law nor the friction is taken
    valid = dict(K_N=3.4e5, n=1.0, normal_valid=1)
    assert FromEstimate(_row(mu=1.2, mu_is_bound=0, **valid), prior, 0.6)[1] == 0.6  # never above the prior's
    assert FromEstimate(_row(mu=0.02, mu_is_bound=0, **valid), prior, 0.6)[1] == 0.1  # the floor
    use = _row(mu=0.8, mu_is_bound=0, usable_mu=0.4, usable_is_bound=0, **valid)
    assert FromEstimate(use, prior, 0.6)[1] == pytest.approx(0.34)  # the usable traction first


def test_the_leg_mpc_reads_each_foot_s_soil_from_its_input():
    from locosoil.diagrams.builders.realistic_robot import MakeControllerPlant
    from locosoil.models.robots.robot import RobotGeometry
    from locosoil.models.soils.terrains import terrain
    from locosoil.systems.control.leg_force_mpc import LegForceMpc, LegForceMpcParams

    plant = MakeControllerPlant(RobotGeometry())
    mpc = LegForceMpc(plant, LegForceMpcParams(), terrain("sand"), 2e-5)
    ctx = mpc.CreateDefaultContext()
    laws, mu = mpc._FootSoils(ctx)  # unconnected: the constructor's soil on every foot
    assert [law.K_N for law in laws] == [9.1e6] * 4 and mu == [0.6] * 4
    est = np.zeros(ESTIMATE_SIZE).reshape(4, FIELDS_PER_FOOT)
    est[:, F["K_N"]], est[:, F["n"]], est[:, F["normal_valid"]] = 3.4e5, 1.0, 1.0
    est[0, F["mu"]], est[0, F["mu_is_bound"]] = 0.4, 0.0
    est[1, F["K_N"]] = 1e3  # a plastic soil's secant: 37 cm under half the weight, past the bound
    est[2:, F["mu_is_bound"]] = 1.0
    mpc.GetInputPort("soil_estimate").FixValue(ctx, est.ravel())
    laws, mu = mpc._FootSoils(ctx)
    assert [law.K_N for law in laws] == [3.4e5, 9.1e6, 3.4e5, 3.4e5]
    assert mu == pytest.approx([0.34, 0.6, 0.6, 0.6])


@pytest.fixture(scope="module")
def sand_trot():
    """A 2.5 s trot at 0.5 m/s on sand (the gait from 0.5 s: five stances per foot), with the
    estimator's forces logged every plant step beside the soil's own."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput

    import locosoil.diagrams.builders.walking as W
    from locosoil.diagrams.scenario.schema import Scenario

    extra, build = {}, DiagramBuilder.Build

    def logged_build(self):
        if self.HasSubsystemNamed("soil_estimator"):
            est, station = self.GetSubsystemByName("soil_estimator"), self.GetSubsystemByName("station")
            extra["f"] = LogVectorOutput(est.GetOutputPort("foot_forces"), self, H)
            extra["cs"] = LogVectorOutput(station.GetOutputPort("contact_state"), self, H)
        return build(self)

    walk, _ = W.WalkPlan("trot", 0.5, duration=2.5)
    DiagramBuilder.Build = logged_build
    simulate = W.SimulateWalk
    try:
        W.SimulateWalk = lambda *a, **k: extra.setdefault("out", simulate(*a, **k))
        result, logs = W.RunWalk(Scenario(terrain="sand", duration=2.5), walk)
    finally:
        DiagramBuilder.Build, W.SimulateWalk = build, simulate
    root = extra["out"][1]
    return result, logs, extra["f"].FindLog(root).data(), extra["cs"].FindLog(root).data()


def test_the_observer_s_compiled_pieces_match_drake_s_multibody_terms():
    """At a random state: the observer's right-hand side (the legs' rows of one compiled
    Newton-Euler pass, and its reference, the plant's inverse dynamics, on every row) equals
    M v_dot + C v - tau_g - B u from Drake's mass matrix, bias and gravity terms, and the compiled
    leg solve recovers chosen foot forces from J_leg^T f with the feet's points and velocities
    Drake's (to rounding: 1e-9 relative)."""
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import JacobianWrtVariable

    from locosoil.models.robots.robot import AddRobot, LEG_NAMES, foot_frame_name
    from locosoil.systems.estimation.foot_force_observer import FootForceObserver, leg_forces
    from locosoil.systems.multibody.serial_leg import RobotLegs, SerialChainArrays

    plant = MultibodyPlant(H)
    AddRobot(plant)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    rng = np.random.default_rng(3)
    nq, nv = plant.num_positions(), plant.num_velocities()
    x0 = plant.GetPositionsAndVelocities(ctx) + 0.05 * rng.standard_normal(nq + nv)
    x0[0:4] /= np.linalg.norm(x0[0:4])
    x1 = x0.copy()
    x1[nq:] += H * rng.standard_normal(nv)
    u = rng.standard_normal(plant.num_actuators())
    mid = 0.5 * (x0 + x1)
    mid[0:4] /= np.linalg.norm(mid[0:4])
    plant.SetPositionsAndVelocities(ctx, mid)
    ref = (plant.CalcMassMatrix(ctx) @ ((x1[nq:] - x0[nq:]) / H) + plant.CalcBiasTerm(ctx)
           - plant.CalcGravityGeneralizedForces(ctx) - plant.MakeActuationMatrix() @ u)
    observer = FootForceObserver(plant)
    chain, qi, vi = SerialChainArrays(plant, RobotLegs(plant))
    rows = vi.ravel()  # the compiled right-hand side has the legs' rows (the observer's), zeros elsewhere
    rhs = observer.residual(x0, x1, u, H)
    assert np.max(np.abs(rhs[rows] - ref[rows])) <= 1e-9 * np.max(np.abs(ref[rows]))
    assert not np.any(np.delete(rhs, rows))
    assert np.max(np.abs(observer.drake_residual(x0, x1, u, H) - ref)) <= 1e-9 * np.max(np.abs(ref))
    plant.SetPositionsAndVelocities(ctx, x1)
    f_true, rhs = 100.0 * rng.standard_normal((4, 3)), np.zeros(nv)
    p, v = np.zeros((4, 3)), np.zeros((4, 3))
    for i, leg in enumerate(LEG_NAMES):
        frame = plant.GetFrameByName(foot_frame_name(leg))
        J = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, frame, np.zeros(3),
                                                    plant.world_frame(), plant.world_frame())
        rhs[vi[i]] = J[:, vi[i]].T @ f_true[i]
        p[i] = plant.CalcPointsPositions(ctx, frame, np.zeros(3), plant.world_frame())[:, 0]
        v[i] = J @ x1[nq:]
    out = np.zeros((4, 9))
    leg_forces(x1, nq, chain, qi, vi, rhs, out)
    assert np.allclose(out[:, 0:3], f_true, rtol=0, atol=1e-9 * np.abs(f_true).max())
    assert np.allclose(out[:, 3:6], p, rtol=0, atol=1e-12) and np.allclose(out[:, 6:9], v, rtol=0, atol=1e-9)


def test_the_force_observer_sees_the_soil_s_force(sand_trot):
    """The foot forces from the joint torques and the model against the soil's own, over stance
    samples above 20 N: median error under 1 N, 95th percentile under 10 N (measured 0.1 N and
    3-5 N; the largest are touchdowns, where the command's state feedback varies within a step).
    The observer's output is two samples behind the soil's log (its update reads the step that
    ended; the log holds the state before the update)."""
    _, logs, f, cs = sand_trot
    obs = f.reshape(4, 3, -1)[:, :, 2:]
    for i in range(4):
        true = cs[8 * i + 2:8 * i + 5, :-2]
        m = true[2] > 20.0
        err = np.abs(obs[i][:, m] - true[:, m])
        assert np.median(err) < 1.0 and np.percentile(err, 95) < 10.0, (i, np.median(err), np.percentile(err, 95))


def test_the_trot_learns_sand_within_the_issue_s_bounds(sand_trot):
    """After three stances of each foot (and at the end): K_N within 10 %, damping within 30 %,
    the law eq. 3; mu within 0.1 of 0.8 where a foot slid at its limit in the last three stances
    (at its touchdowns), else a correct lower bound (at most 0.8). Measured: K within 1 %, damping
    within 11 %. The leg MPC's pyramid (0.6 along each axis, inscribed in Coulomb's cone) never
    asks a foot for sand's 0.8, so no foot slides at its limit and every row is a bound: before,
    the pyramid circumscribed the cone (0.85 along its diagonals) and half the rows were values
    within 0.01; with the inscribed pyramid, a slide of millimetres at a ratio near the largest
    (0.57) was read as the limit (0.23 off), and a value now asks for a slide past `usable_slip`
    (1 cm) from the touchdown point (traction_fit), the point where the foot entered the ground.
    The values' error is asked where the feet slide: test_soil_adaptation.py (mu 0.12 and 0.15)."""
    from locosoil.analysis.outcome.soil_estimate_metrics import SoilTruth, at_stance_end, estimate_error

    result, logs, _, _ = sand_trot
    truth = SoilTruth("sand", 9.1e6, 9e3, 1.0, False, 0.8)
    rows = at_stance_end(logs["times"], logs["contact"], logs["soil_estimate"], 3, 0.5)
    values = 0
    for row in rows + [np.asarray(logs["soil_estimate"])[FIELDS_PER_FOOT * i:FIELDS_PER_FOOT * (i + 1), -1]
                       for i in range(4)]:
        e = estimate_error(row, truth)
        assert abs(e["K_N_rel"]) <= 0.1 and abs(e["damping_rel"]) <= 0.3 and e["law_right"], e
        assert e["mu_bound_correct"] if e["mu_is_bound"] else e["mu_abs"] <= 0.1, repr(e)
        values += not e["mu_is_bound"]
    assert values == 0
    assert set(result.soil_estimate["soil_estimate"]) == {"front_left", "front_right", "rear_left", "rear_right"}


def test_the_compiled_packing_is_the_regressions_own_estimates_in_the_estimate_layout():
    """SoilEstimator packs its `soil_estimate` with estimator_step.pack_estimate (compiled). From
    banks fitted to four feet's stances (sand, and eq. 4 at n 1.3) and traction statistics, each
    field must be normal_estimate's / traction_estimate's value for that foot, the bounds' flags as
    1 / 0, a nan as 0 and an infinity as 1e9 (the layout systems.soil.soil_estimate reads)."""
    from pydrake.multibody.plant import MultibodyPlant

    from locosoil.models.robots.robot import AddRobot
    from locosoil.systems.estimation.estimator_step import pack_estimate
    from locosoil.systems.estimation.soil_estimator import SoilEstimator
    from locosoil.systems.estimation.soil_regression import N_CANDIDATES

    plant = MultibodyPlant(H)
    AddRobot(plant)
    plant.Finalize()
    est = SoilEstimator(plant, H)
    params, S = RegressionParams(), est._S
    theta, R, z, J, N = initial_normal(4, params.p0)
    laws = [SAND, SoilLaw(K_N=2e8, damping=4e9, n=1.3, nonlinear=True, K_H=6.9e6, B_H=7.9e3, mu=0.8)]
    for foot in range(3):  # the fourth foot has no samples: its fields are the empty bank's
        d, v, f = _stance(laws[foot % 2], (3 + foot) * 1e-3)
        for di, vi, fi in zip(d, v, f):
            if fi > params.min_force and di > 0:
                active = np.arange(4) == foot
                theta, R, z, J, N = update_normal(theta, R, z, J, N, active, [di] * 4, [vi] * 4, [fi] * 4, params)
    friction = initial_traction(4)
    for k in range(20):  # foot 0 slides at 0.4, foot 1 holds at a rising ratio (a bound), the others see none
        friction = update_traction(friction, [True, True, False, False], [True, True, False, False],
                                   [300.0, 300.0, 0.0, 0.0], [120.0, 7.5 * k, 0.0, 0.0], [0.05, 0.0, 0.0, 0.0],
                                   np.array([[0.001 * k, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]), TractionParams())
    Y = np.array([1e6, 1e6, 1e6, 0.0])
    xd = np.zeros(S["forces"].stop)
    for key, value in (("theta", theta), ("R", R), ("z", z), ("J", J), ("N", N), ("Y", Y), ("friction", friction)):
        xd[S[key]] = np.ravel(value)
    pack_estimate(xd, est._at, S["estimate"].start, est._normal_prm, est._traction_prm, N_CANDIDATES, est._cols)
    got = xd[S["estimate"]].reshape(4, FIELDS_PER_FOOT)

    normal = normal_estimate(theta, R, J, N, params, Y)
    mu, bound, sd_mu, shear_K, usable, usable_bound = traction_estimate(friction, TractionParams())
    want = np.zeros((4, FIELDS_PER_FOOT))
    for field, key in (("K_N", "K"), ("damping", "damping"), ("n", "n"), ("nonlinear", "nonlinear"),
                       ("normal_valid", "valid"), ("sd_K_rel", "sd_K"), ("sd_damping_rel", "sd_b"), ("sd_n", "sd_n")):
        want[:, F[field]] = normal[key]
    for field, value in (("mu", mu), ("mu_is_bound", bound.astype(float)), ("sd_mu", sd_mu), ("shear_K", shear_K),
                         ("usable_mu", usable), ("usable_is_bound", usable_bound.astype(float)), ("samples", N)):
        want[:, F[field]] = value
    want = np.nan_to_num(want, posinf=1e9)
    assert N[0] > 0 and N[3] == 0 and np.isinf(normal["sd_K"][3])  # filled banks and an empty one
    np.testing.assert_array_equal(got, want)  # the same arithmetic: exactly
