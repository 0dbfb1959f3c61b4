"""LinearMpc: zero error gives zero correction, bounds, control horizon, purity, fallback."""

import numpy as np
import pytest

from locosoil.systems.control.condensed_model import zoh_discretize
from locosoil.systems.control.linear_mpc import STATUS_FALLBACK, STATUS_OPTIMAL, LinearMpc, MpcHorizon

T = 0.02


def _double_integrator(u_max=5.0, **kw):
    A, B = zoh_discretize(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), T)
    mpc = LinearMpc(2, 1, 2, MpcHorizon(), Q=[1e4, 1.0], R=1e-2, u_min=[-u_max], u_max=[u_max], **kw)
    mpc.SetModel(A, B, np.eye(2))
    return mpc, A, B


def test_zoh_of_a_double_integrator_is_closed_form():
    A, B = zoh_discretize(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), T)
    np.testing.assert_allclose(A, [[1, T], [0, 1]], atol=1e-15)
    np.testing.assert_allclose(B, [[T * T / 2], [T]], atol=1e-15)


@pytest.mark.parametrize("soil", ["stiff, quasi-static", "soft, slow", "one foot at the 10 us floor"])
def test_the_leg_models_closed_form_is_the_matrix_exponential_of_its_continuous_model(soil):
    """LegModel's closed-form hold equals expm of LegModelContinuous's block to rounding (1e-12 of
    each matrix's largest entry): a soil time constant from 10 us (the floor) to 1 s."""
    from locosoil.systems.control.leg_model import LegModel, LegModelContinuous

    K, Bs = {"stiff, quasi-static": ([1e6] * 4, [1e2] * 4), "soft, slow": ([1e4] * 4, [1e4] * 4),
             "one foot at the 10 us floor": ([2e5, 3e4, 5e5, 2e5], [1e-3, 3e3, 1e1, 2e2])}[soil]
    Psi = np.random.default_rng(3).normal(size=(6, 12))
    A_c, B_c, Bw_c = LegModelContinuous(Psi, K, Bs)
    Ad, Bd = zoh_discretize(A_c, np.hstack([B_c, Bw_c]), T)
    for closed, ref in zip(LegModel(Psi, K, Bs, T), (Ad, Bd[:, :12], Bd[:, 12:])):
        np.testing.assert_allclose(closed, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    # and it is not the identity's hold: the soil's lag decays (a broken decay would pass above only by accident)
    assert LegModel(Psi, K, Bs, T)[0][12, 12] < 1.0


def test_zero_error_gives_zero_correction():
    mpc, _, _ = _double_integrator()
    sol = mpc.Solve(np.zeros(2), np.zeros(2), u_prev=np.zeros(1))
    assert sol.status == STATUS_OPTIMAL
    np.testing.assert_allclose(sol.plan, 0.0, atol=1e-6)


def test_bounds_hold_and_the_error_is_corrected():
    mpc, A, B = _double_integrator(u_max=2.0)
    x, u = np.array([1.0, 0.0]), np.zeros(1)
    for _ in range(300):
        sol = mpc.Solve(x, np.zeros(2), u_prev=u)
        assert np.all(np.abs(sol.plan) <= 2.0 + 1e-6)
        u = sol.u
        x = A @ x + B @ u
    assert abs(x[0]) < 1e-4


def test_moves_after_the_control_horizon_equal_the_third():
    mpc, A, B = _double_integrator()
    x0 = np.array([0.3, -0.1])
    sol = mpc.Solve(x0, np.zeros(2), u_prev=np.zeros(1))
    # Simulating the plan with moves 4..10 held at the third reproduces the MPC's prediction.
    x, ys = x0.copy(), []
    for k in range(10):
        x = A @ x + B @ sol.plan[min(k, 2)]
        ys.append(x.copy())
    np.testing.assert_allclose(mpc.Predict(x0, sol.plan), np.array(ys), atol=1e-12)


def test_solve_does_not_mutate_its_inputs():
    mpc, _, _ = _double_integrator()
    x0, r, u_prev, w = np.array([0.2, 0.0]), np.array([0.1, 0.0]), np.array([0.5]), np.array([0.0, 0.01])
    copies = [a.copy() for a in (x0, r, u_prev, w)]
    mpc.Solve(x0, r, u_prev, w=w)
    for a, c in zip((x0, r, u_prev, w), copies):
        np.testing.assert_array_equal(a, c)


def test_forced_failure_takes_the_shifted_previous_plan():
    mpc, _, _ = _double_integrator()
    first = mpc.Solve(np.array([0.5, 0.0]), np.zeros(2), u_prev=np.zeros(1))
    mpc.force_failure = True
    second = mpc.Solve(np.array([0.4, 0.1]), np.zeros(2), u_prev=first.u)
    assert second.status == STATUS_FALLBACK
    np.testing.assert_allclose(second.plan, np.vstack([first.plan[1:], first.plan[-1:]]))


def test_output_bounds_hold_over_the_horizon():
    A, B = zoh_discretize(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), T)
    mpc = LinearMpc(2, 1, 2, MpcHorizon(), Q=[1e4, 1.0], R=1e-4, y_max=[0.05, np.inf])
    mpc.SetModel(A, B, np.eye(2))
    sol = mpc.Solve(np.zeros(2), np.array([1.0, 0.0]), u_prev=np.zeros(1))
    assert np.all(mpc.Predict(np.zeros(2), sol.plan)[:, 0] <= 0.05 + 1e-5)


def test_a_per_solve_output_bound_replaces_the_constructors_where_it_bounds():
    """SolveWith's y_max: a state already past the constructor's bound (x = 0.08 > 0.05) leaves no
    feasible plan (the fallback); the bound raised to it for this solve is feasible, held over the
    horizon, and a state the constructor leaves unbounded (the velocity) stays unbounded (its
    entry 0 here is ignored); the next solve without it has the constructor's again."""
    A, B = zoh_discretize(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), T)
    mpc = LinearMpc(2, 1, 2, MpcHorizon(), Q=[1e4, 1.0], R=1e-4, u_min=[-1.0], u_max=[1.0], y_max=[0.05, np.inf])
    model = mpc.Condense(A, B, np.eye(2))
    x0, r = np.array([0.08, 0.0]), np.array([0.1, 0.0])
    plan = np.zeros((mpc.Nc, 1))
    stuck = mpc.SolveWith(model, x0, r, np.zeros(1), plan=plan)
    assert stuck.status == STATUS_FALLBACK
    def peaks(bound):
        sol = mpc.SolveWith(model, x0, r, np.zeros(1), plan=plan, y_max=bound)
        x, top, rising = x0.copy(), 0.0, 0.0
        for k in range(mpc.N):
            x = A @ x + B @ sol.plan[min(k, mpc.Nc - 1)]
            top, rising = max(top, x[0]), max(rising, x[1])
        return sol.status, top, rising

    status, top, _ = peaks([0.08, 0.0])
    assert status == STATUS_OPTIMAL and top <= 0.08 + 1e-6
    status, top, rising = peaks([0.2, 0.0])  # towards r = 0.1: it rises (v > 0 despite the 0 entry)
    assert status == STATUS_OPTIMAL and top > 0.09 and rising > 0.1
    assert mpc.SolveWith(model, x0, r, np.zeros(1), plan=plan).status == STATUS_FALLBACK


def test_unconstrained_path_is_the_qp_optimum_and_binding_constraints_go_to_the_solver():
    """The closed-form path agrees with OSQP when no constraint binds (1e-6: OSQP's eps 1e-7 on
    a problem scaled ~10); a binding bound goes to OSQP and is held."""
    mpc, _, _ = _double_integrator(u_max=50.0)
    x0 = np.array([0.002, -0.001])
    fast = mpc.Solve(x0, np.zeros(2), u_prev=np.zeros(1))
    assert mpc.last_method == "unconstrained" and np.all(np.abs(fast.plan) < 50.0)
    mpc.Reset()
    mpc._Feasible = lambda *a: False  # force the solver path on the same problem
    slow = mpc.Solve(x0, np.zeros(2), u_prev=np.zeros(1))
    assert mpc.last_method == "osqp"
    np.testing.assert_allclose(fast.plan, slow.plan, rtol=1e-6, atol=1e-6)
    assert fast.cost == pytest.approx(slow.cost, rel=1e-6, abs=1e-9)
    tight, _, _ = _double_integrator(u_max=0.5)
    sol = tight.Solve(np.array([1.0, 0.0]), np.zeros(2), u_prev=np.zeros(1))
    assert tight.last_method == "osqp" and np.max(np.abs(sol.plan)) == pytest.approx(0.5, abs=1e-6)


def test_a_new_model_updates_the_program_in_place():
    """A new model on a built MPC keeps its MathematicalProgram and solves as a fresh one would."""
    A2, B2 = zoh_discretize(np.array([[0.0, 1.0], [-1.0, -0.2]]), np.array([[0.0], [2.0]]), T)
    mpc = LinearMpc(2, 1, 2, MpcHorizon(), Q=[1e4, 1.0], R=1e-2, u_min=[-0.5], u_max=[0.5], y_max=[0.05, np.inf])
    mpc.SetModel(*zoh_discretize(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), T), np.eye(2))
    mpc.Solve(np.zeros(2), np.array([0.04, 0.0]), u_prev=np.zeros(1))  # the input bound binds: builds it
    assert mpc.last_method == "osqp"
    prog = mpc._prog
    mpc.SetModel(A2, B2, np.eye(2))
    mpc.Reset()
    fresh = LinearMpc(2, 1, 2, MpcHorizon(), Q=[1e4, 1.0], R=1e-2, u_min=[-0.5], u_max=[0.5], y_max=[0.05, np.inf])
    fresh.SetModel(A2, B2, np.eye(2))
    for x0 in (np.array([0.002, 0.0]), np.array([0.0, 0.0]), np.array([1.0, 0.0])):  # bound-active, infeasible
        a = mpc.Solve(x0, np.array([0.04, 0.0]), u_prev=np.zeros(1))
        b = fresh.Solve(x0, np.array([0.04, 0.0]), u_prev=np.zeros(1))
        assert mpc.last_method == fresh.last_method
        np.testing.assert_allclose(a.plan, b.plan, rtol=1e-6, atol=1e-7)
    assert mpc._prog is prog


def test_solve_with_is_pure_in_the_model_and_plan():
    """SolveWith keeps nothing of a run: the same arguments give the same plan, whatever was
    solved in between with another model (the scratch program is reloaded), and the models
    are immutable."""
    mpc, A, B = _double_integrator(u_max=0.5)
    m1 = mpc.Condense(A, B, np.eye(2))
    A2, B2 = zoh_discretize(np.array([[0.0, 1.0], [-1.0, -0.2]]), np.array([[0.0], [2.0]]), T)
    m2 = mpc.Condense(A2, B2, np.eye(2))
    x0, plan = np.array([1.0, 0.0]), np.full((3, 1), 0.1)
    first = mpc.SolveWith(m1, x0, np.zeros(2), np.zeros(1), plan=plan)
    other = mpc.SolveWith(m2, x0, np.zeros(2), np.zeros(1), plan=plan)
    again = mpc.SolveWith(m1, x0, np.zeros(2), np.zeros(1), plan=plan)
    assert first.method == "osqp" and other.method == "osqp"
    np.testing.assert_array_equal(first.plan, again.plan)
    assert first.cost == again.cost and abs(first.cost - other.cost) > 1.0  # the other model did solve
    with pytest.raises(ValueError):
        m1.H[0, 0] = 0.0  # read-only
    import copy

    assert copy.deepcopy(m1) is m1


def test_the_fallback_plan_respects_this_calls_bounds():
    """A failed solve shifts the last plan, clipped to the bounds of this call (a foot that has
    just lifted gets no force from the fallback either)."""
    mpc, A, B = _double_integrator(u_max=5.0)
    model = mpc.Condense(A, B, np.eye(2))
    plan = np.array([[1.0], [2.0], [3.0]])
    sol = mpc.SolveWith(model, np.zeros(2), np.zeros(2), np.zeros(1), plan=plan, fail=True,
                        u_min=np.array([[-5.0], [0.0], [-5.0]]), u_max=np.array([[5.0], [0.0], [5.0]]))
    assert sol.status == STATUS_FALLBACK
    np.testing.assert_array_equal(sol.plan, [[2.0], [0.0], [3.0]])


@pytest.mark.parametrize("full_Q, identity_C, with_D, Nc", [(False, True, False, 3), (False, True, False, 1),
                                                           (False, True, False, 6), (True, False, True, 3)])
def test_condensed_matrices_equal_the_stacked_prediction(full_Q, identity_C, with_D, Nc):
    """Condense's shortcuts (Qbar's blocks used one by one, no C products when y = x, the constant
    Hessian part formed once; compiled where y = x and Q is diagonal, at control horizons of one
    move, three, and the whole prediction) against the dense definitions: Gam and Phi from simulating the model
    move by move, H = Gam' Qbar Gam + Dd' Rbar Dd + Rubar with Qbar the dense block diagonal. Same
    arithmetic to rounding: 1e-9 relative."""
    rng = np.random.default_rng(3)
    nx, nu, N = 4, 2, 6
    ny = nx if identity_C else 3
    A = np.eye(nx) + 0.05 * rng.normal(size=(nx, nx))
    B = rng.normal(size=(nx, nu))
    C = np.eye(nx) if identity_C else rng.normal(size=(ny, nx))
    D = rng.normal(size=(ny, nu)) if with_D else None
    L = rng.normal(size=(ny, ny))
    Q = L @ L.T + np.eye(ny) if full_Q else rng.uniform(1.0, 5.0, ny)
    mpc = LinearMpc(nx, nu, ny, MpcHorizon(T, N, Nc), Q=Q, R=rng.uniform(0.1, 1.0, nu), Ru=0.3)
    m = mpc.Condense(A, B, C, D)
    # Reference: outputs y[1..N] of moves U (move k: min(k, Nc - 1)) by simulation, column by column.
    Dm = np.zeros((ny, nu)) if D is None else D

    def outputs(x0, U):
        x, ys = x0, []
        for k in range(N):
            x = A @ x + B @ U[min(k, Nc - 1)]
            ys.append(C @ x + Dm @ U[min(k + 1, Nc - 1)])
        return np.concatenate(ys)

    Gam = np.column_stack([outputs(np.zeros(nx), np.eye(Nc * nu)[j].reshape(Nc, nu)) for j in range(Nc * nu)])
    Phi = np.column_stack([outputs(np.eye(nx)[j], np.zeros((Nc, nu))) for j in range(nx)])
    Qbar = np.kron(np.eye(N), np.diag(Q) if np.ndim(Q) == 1 else Q)
    Dd = np.eye(Nc * nu) - np.eye(Nc * nu, k=-nu)
    Rbar = np.kron(np.eye(Nc), np.diag(mpc.R))
    reps = np.ones(Nc)
    reps[-1] = N - Nc + 1
    H = Gam.T @ Qbar @ Gam + Dd.T @ Rbar @ Dd + np.kron(np.diag(reps), np.diag(mpc.Ru))
    for got, want in ((m.Gam, Gam), (m.Phi, Phi), (m.GamTQ, Gam.T @ Qbar), (m.H, H)):
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * np.abs(want).max())
    c, low = m.H_factor
    U = np.triu(c) if not low else np.tril(c).T
    np.testing.assert_allclose(U.T @ U, H, rtol=1e-9, atol=1e-9 * np.abs(H).max())
    assert not m.H.flags.writeable and not m.Gam.flags.writeable  # shared by Contexts: read-only
