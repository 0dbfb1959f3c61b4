"""The daqp path of LinearMpc: the QP read from the program is the program's (closed form), and
daqp's solution agrees with Drake's OSQP and Clarabel on the same programs, fixed variables and
the rows they alone touch removed."""

import numpy as np
import pytest
from pydrake.solvers import MathematicalProgram

from locosoil.systems.control.dense_qp import DenseQp, SolveDaqp, daqp_available
from locosoil.systems.control.condensed_model import zoh_discretize
from locosoil.systems.control.linear_mpc import STATUS_OPTIMAL, LinearMpc, MpcHorizon

pytestmark = pytest.mark.skipif(not daqp_available(), reason="daqp is the `fast` extra")


def test_the_qp_read_from_a_program_is_its_costs_and_constraints():
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(3, "x")
    Q = np.array([[4.0, 1.0, 0.0], [1.0, 3.0, 0.0], [0.0, 0.0, 2.0]])
    prog.AddQuadraticCost(Q, np.array([1.0, -2.0, 0.5]), x, is_convex=True)
    prog.AddLinearCost(np.array([0.5, 0.0]), 0.0, x[[0, 2]])
    prog.AddBoundingBoxConstraint(-1.0, 2.0, x[1])
    prog.AddLinearConstraint(np.array([[1.0, 1.0]]), [-np.inf], [1.5], x[[0, 2]])
    prog.AddLinearEqualityConstraint(np.array([[1.0, -1.0, 1.0]]), [0.25], x)
    qp = DenseQp.FromProgram(prog)
    np.testing.assert_array_equal(qp.H, Q)
    np.testing.assert_array_equal(qp.g, [1.5, -2.0, 0.5])
    np.testing.assert_array_equal(qp.lb, [-np.inf, -1.0, -np.inf])
    np.testing.assert_array_equal(qp.ub, [np.inf, 2.0, np.inf])
    np.testing.assert_array_equal(qp.A, [[1.0, 0.0, 1.0], [1.0, -1.0, 1.0]])
    np.testing.assert_array_equal(qp.lo, [-np.inf, 0.25])
    np.testing.assert_array_equal(qp.hi, [1.5, 0.25])
    # Its solution by daqp is the program's by Drake's solver, to the solver's tolerance.
    from pydrake.solvers import Solve

    ref = Solve(prog)
    r = SolveDaqp(qp)
    assert ref.is_success() and r.success
    np.testing.assert_allclose(r.x, ref.GetSolution(x), atol=1e-6)
    assert qp.violation(r.x) < 1e-8


def test_an_asymmetric_hessian_given_to_the_program_is_read_back_as_its_symmetric_part():
    """The reader leaves H as the program holds it: Drake keeps (Q + Q') / 2 of a QuadraticCost's
    Q (the cost x' Q x is the same), and two costs on overlapping variables add up."""
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(3, "x")
    prog.AddQuadraticCost(np.array([[2.0, 3.0], [-1.0, 4.0]]), np.zeros(2), x[[0, 1]], is_convex=True)
    prog.AddQuadraticCost(np.array([[1.0, 2.0], [0.0, 1.0]]), np.zeros(2), x[[1, 2]], is_convex=True)
    qp = DenseQp.FromProgram(prog)
    np.testing.assert_array_equal(qp.H, [[2.0, 1.0, 0.0], [1.0, 5.0, 1.0], [0.0, 1.0, 1.0]])


def test_a_program_with_a_cost_that_is_not_a_qps_is_refused():
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(2, "x")
    prog.AddCost(lambda v: v[0] ** 4, vars=x)
    with pytest.raises(ValueError, match="not a QP"):
        DenseQp.FromProgram(prog)


def _contact_mpc(solver):
    """A 4-'foot' force MPC on a point mass (position, velocity; 4 forces of 3): friction
    pyramids as general rows, f_z >= 10 N by the bounds, a 'swing' foot's force fixed at zero per
    move by its bounds, a height floor as an output bound, Nc = 10."""
    nx, nu = 6, 12
    A_c = np.zeros((6, 6))
    A_c[0:3, 3:6] = np.eye(3)
    B_c = np.zeros((6, 12))
    for i in range(4):
        B_c[3:6, 3 * i:3 * i + 3] = np.eye(3) / 20.0
    A, B = zoh_discretize(A_c, B_c, 0.02)
    mu = 0.6
    G_foot = np.array([[1, 0, -mu], [-1, 0, -mu], [0, 1, -mu], [0, -1, -mu]], float)  # the pyramid
    G = np.kron(np.eye(4), G_foot)
    mpc = LinearMpc(nx, nu, nx, MpcHorizon(0.02, 10, 10), Q=[1e6] * 3 + [1e3] * 3, R=1e-3,
                    u_min=np.tile([-500.0, -500.0, 10.0], 4), u_max=np.tile([500.0, 500.0, 400.0], 4),
                    y_min=[-np.inf, -np.inf, -0.05] + [-np.inf] * 3, y_max=[np.inf] * 6, G_u=G, g_u=np.zeros(16),
                    solver=solver)
    mpc.SetModel(A, B, np.eye(nx))
    return mpc


@pytest.mark.parametrize("seed", range(8))
def test_daqp_agrees_with_osqp_and_clarabel_on_a_contact_schedule(seed):
    rng = np.random.default_rng(seed)
    ref_mpc = _contact_mpc("osqp")
    x0 = np.concatenate([rng.normal(0, 0.02, 3), rng.normal(0, 0.2, 3)])
    r = np.zeros(6)
    w = np.array([0, 0, 0, 0, 0, -9.81 * 0.02])  # gravity over a tick
    lo, hi = np.tile(ref_mpc.u_min, (10, 1)), np.tile(ref_mpc.u_max, (10, 1))
    for k in range(10):  # a trot-like schedule: a pair of feet in swing in some moves
        if (k + seed) % 4 < 2:
            for foot in ((0, 3) if seed % 2 else (1, 2)):
                lo[k, 3 * foot:3 * foot + 3] = hi[k, 3 * foot:3 * foot + 3] = 0.0
    sols = {}
    for solver in ("osqp", "clarabel", "daqp"):
        mpc = ref_mpc.WithSolver(solver)
        sols[solver] = mpc.SolveWith(mpc.model, x0, r, np.zeros(12), w=w, u_min=lo, u_max=hi)
    for solver, sol in sols.items():
        assert sol.status == STATUS_OPTIMAL, solver
    # On the program's own QP (each cost is 1/2 U'HU + g'U of the same program): daqp's cost is no
    # higher than the interior-point Clarabel's, which stops at its tolerance (measured: lower on
    # every seed, by 3e-5 of 4e4); OSQP's is lower still only by violating rows by ~1e-5 N.
    costs = {s: float(sol.cost) for s, sol in sols.items()}
    assert costs["daqp"] <= costs["clarabel"] + 1e-9 * abs(costs["daqp"])
    # And the plans agree: measured 1.6e-3 of the largest force against Clarabel, 1.5e-3 against
    # OSQP (as on the walking MPC's QPs); bound 5e-3.
    scale = max(1.0, np.abs(sols["clarabel"].plan).max())
    np.testing.assert_allclose(sols["daqp"].plan, sols["clarabel"].plan, atol=5e-3 * scale)
    np.testing.assert_allclose(sols["daqp"].plan, sols["osqp"].plan, atol=5e-3 * scale)
    assert sols["daqp"].method == "daqp" and sols["daqp"].iterations > 0
    fixed = lo == hi
    assert np.all(sols["daqp"].plan[fixed] == 0.0)  # the fixed forces are exactly zero



def _screened_and_whole(seed, shift):
    """A strictly convex QP of 30 variables and 200 rows and its (whole, screened) solves by daqp,
    warm-started from the optimum of a neighbour whose linear cost is `shift` x N(0, 1) away."""
    rng = np.random.default_rng(seed)
    n, m = 30, 200
    L = rng.normal(size=(n, n))
    H = L @ L.T + n * np.eye(n)
    A = rng.normal(size=(m, n))
    qp = DenseQp(H, rng.normal(size=n) * 40.0, np.full(n, -5.0), np.full(n, 5.0), A, np.full(m, -np.inf),
                 rng.uniform(1.0, 8.0, m))
    near = DenseQp(H, qp.g + rng.normal(size=n) * shift, qp.lb, qp.ub, A, qp.lo, qp.hi)
    guess = SolveDaqp(near, screen=0.0).x
    return qp, SolveDaqp(qp, guess, screen=0.0), SolveDaqp(qp, guess)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("shift", [20.0, 200.0])
def test_the_rows_screened_out_at_the_warm_start_do_not_change_the_optimum(seed, shift):
    """Screened (the rows near their bounds at the warm start first, the ones the solution
    violates added) and whole: the same optimum to daqp's tolerance, over fewer rows."""
    qp, whole, screened = _screened_and_whole(seed, shift)
    assert whole.success and screened.success
    np.testing.assert_allclose(screened.x, whole.x, atol=1e-7)
    assert qp.violation(screened.x) < 1e-6
    assert screened.size[1] < whole.size[1] == len(qp.lo)


def test_a_row_the_screen_left_out_is_brought_in():
    """From a far neighbour's optimum some row active at the optimum was not near its bound: the
    screened solve went back to daqp with it (and still agrees, above)."""
    assert max(_screened_and_whole(seed, 200.0)[2].solves for seed in range(4)) > 1


def test_a_variable_held_at_a_nonzero_value_moves_the_free_ones_as_the_closed_form_does():
    """x_3 held at 2 (lb = ub): the free variables solve the QP with H's coupling to it in their
    linear term and its part of each row moved to the row's bound. Closed form: the row
    x_1 + x_2 + x_3 <= 1 is active (the free minimizer breaks it), so the KKT system of the
    free variables with that row as an equality gives the optimum."""
    H = np.array([[2.0, 0.5, 0.3], [0.5, 1.0, 0.2], [0.3, 0.2, 1.0]])
    g = np.array([-1.0, 0.5, 0.0])
    lb, ub = np.array([-10.0, -10.0, 2.0]), np.array([10.0, 10.0, 2.0])
    A = np.array([[1.0, 1.0, 1.0], [0.0, 0.0, 1.0]])  # the second row: the held variable alone, satisfied
    qp = DenseQp(H, g, lb, ub, A, np.full(2, -np.inf), np.array([1.0, 3.0]))
    Hf, gf = H[:2, :2], g[:2] + H[:2, 2] * 2.0
    free_min = np.linalg.solve(Hf, -gf)
    assert free_min.sum() + 2.0 > 1.0  # the row is active at the optimum
    kkt = np.block([[Hf, np.ones((2, 1))], [np.ones((1, 2)), np.zeros((1, 1))]])
    expected = np.linalg.solve(kkt, np.r_[-gf, 1.0 - 2.0])[:2]
    for guess in (None, np.zeros(3), np.array([5.0, 5.0, 2.0])):
        r = SolveDaqp(qp, guess)
        assert r.success
        np.testing.assert_allclose(r.x, [*expected, 2.0], atol=1e-9)
