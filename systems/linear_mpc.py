"""LinearMpc: a condensed linear MPC on Drake's MathematicalProgram (Section III-B, eq. 11).

Model (discrete LTI, zero-order hold at the controller period T):
    x[k+1] = A x[k] + B u[k] + w,    y[k] = C x[k] + D u[k]
with w a known affine term (gravity, an estimated disturbance). Prediction horizon N, control
horizon Nc: the decision is the first Nc moves U = [u0 .. u_{Nc-1}]; moves Nc..N-1 equal the
last one. Cost (eq. 11), tracking plus input rate:
    sum_{k=1..N} |y[k] - r|^2_Q  +  sum_{k=0..Nc-1} |u[k] - u[k-1]|^2_R  (+ |u - u_ref|^2_Ru)
with u[-1] the input applied last. Constraints: input bounds, output bounds on y[1..N], and
general linear constraints G_u u[k] <= g_u on every move.

The program is built once; `SetModel` recomputes the condensed matrices (and H's Cholesky
factor) and updates the program's cost and output rows in place. Each solve first takes the unconstrained minimizer U = -H^-1 g (one
back-substitution): the QP is convex, so when U satisfies every constraint it is the optimum,
exactly, and the solver is skipped. Otherwise the program's linear cost term and bounds are
updated in place and the reused solver starts from the shifted last plan. A failed solve returns the shifted previous plan (`status` says which) and
never raises.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from pydrake.solvers import ClarabelSolver, MathematicalProgram, OsqpSolver, SolverOptions
from scipy.linalg import cho_factor, cho_solve

STATUS_OPTIMAL = 0
STATUS_FALLBACK = 1  # the solver failed; the shifted previous plan was used
STATUS_NO_PLAN = 2  # the solver failed on the first solve; the reference input was used


@dataclasses.dataclass(frozen=True)
class MpcHorizon:
    period: float = 0.02  # s, controller sampling time (Table II)
    prediction: int = 10  # steps (Table II)
    control: int = 3  # steps (Table II)


@dataclasses.dataclass
class MpcSolution:
    u: np.ndarray  # the first move, to apply now
    plan: np.ndarray  # Nc x nu, the moves
    status: int
    solve_time: float  # s
    cost: float


def zoh_discretize(A_c: np.ndarray, B_c: np.ndarray, T: float):
    """Zero-order-hold discretization (exact, by the matrix exponential of [[A, B], [0, 0]])."""
    from scipy.linalg import expm

    n, m = B_c.shape
    blk = np.zeros((n + m, n + m))
    blk[:n, :n], blk[:n, n:] = A_c, B_c
    E = expm(blk * T)
    return E[:n, :n], E[:n, n:]


class LinearMpc:
    """Condensed linear MPC; see the module docstring.

    Args:
        nx, nu, ny: sizes.
        horizon: MpcHorizon.
        Q: ny x ny (or ny vector) tracking weight; R: nu (rate weight); Ru: nu (weight on
            u - u_ref, may be 0).
        u_min, u_max: input bounds (nu, may be +-inf); y_min, y_max: output bounds (ny).
        G_u, g_u: general linear constraints G_u u <= g_u on each move (or None).
        solver: "osqp" or "clarabel".
    """

    def __init__(self, nx, nu, ny, horizon: MpcHorizon, Q, R, Ru=None, u_min=None, u_max=None,
                 y_min=None, y_max=None, G_u=None, g_u=None, solver="osqp", tolerance=1e-7):
        self.nx, self.nu, self.ny = nx, nu, ny
        self.N, self.Nc = horizon.prediction, horizon.control
        self.horizon = horizon
        self.Q = np.diag(Q) if np.ndim(Q) == 1 else np.asarray(Q, float)
        self.R = np.asarray(R, float) * np.ones(nu)
        self.Ru = np.zeros(nu) if Ru is None else np.asarray(Ru, float) * np.ones(nu)
        self.u_min = np.full(nu, -np.inf) if u_min is None else np.asarray(u_min, float)
        self.u_max = np.full(nu, np.inf) if u_max is None else np.asarray(u_max, float)
        self.y_min = None if y_min is None else np.asarray(y_min, float)
        self.y_max = None if y_max is None else np.asarray(y_max, float)
        self.G_u = None if G_u is None else np.asarray(G_u, float)
        self.g_u = None if g_u is None else np.asarray(g_u, float)
        self._solver_name = solver
        self._solver = OsqpSolver() if solver == "osqp" else ClarabelSolver()
        self._options = SolverOptions()
        if solver == "osqp":
            sid = OsqpSolver.id()
            self._options.SetOption(sid, "polishing", 0)
            self._options.SetOption(sid, "eps_abs", float(tolerance))
            self._options.SetOption(sid, "eps_rel", float(tolerance))
            self._options.SetOption(sid, "max_iter", 20000)
            self._options.SetOption(sid, "verbose", 0)
        self._prev_plan = None
        self._built = False
        self.A = self.B = self.C = self.D = None
        self.force_failure = False  # test hook: the next solves fail as a solver failure would
        self.last_method = None  # "unconstrained", "osqp" or "clarabel": what gave the last plan

    # ---- model ------------------------------------------------------------------------------
    def SetModel(self, A, B, C, D=None):
        """Sets (A, B, C, D) and rebuilds the condensed matrices and the program."""
        self.A, self.B, self.C = (np.asarray(M, float) for M in (A, B, C))
        self.D = np.zeros((self.ny, self.nu)) if D is None else np.asarray(D, float)
        N, Nc, nx, nu, ny = self.N, self.Nc, self.nx, self.nu, self.ny
        # x[k] = Ak x0 + sum_j Bk_j U_j + Wk w, k = 1..N; move index of step k: min(k, Nc-1).
        Phi = np.zeros((N * ny, nx))
        Gam = np.zeros((N * ny, Nc * nu))
        Wmat = np.zeros((N * ny, nx))
        Ax = np.eye(nx)
        Sx = np.zeros((nx, Nc * nu))  # d x[k] / d U
        Sw = np.zeros((nx, nx))  # d x[k] / d w
        for k in range(N):
            move = min(k, Nc - 1)
            Sx = self.A @ Sx
            Sx[:, move * nu:(move + 1) * nu] += self.B
            Sw = self.A @ Sw + np.eye(nx)
            Ax = self.A @ Ax
            rows = slice(k * ny, (k + 1) * ny)
            Phi[rows] = self.C @ Ax
            Gam[rows] = self.C @ Sx
            Wmat[rows] = self.C @ Sw
            nxt = min(k + 1, Nc - 1)  # y[k+1] = C x[k+1] + D u[k+1]
            Gam[rows, nxt * nu:(nxt + 1) * nu] += self.D
        self._Phi, self._Gam, self._W = Phi, Gam, Wmat
        Qbar = np.kron(np.eye(N), self.Q)
        # Rate: D_u U - E u_prev, D_u the first-difference operator over Nc moves.
        Dd = np.eye(Nc * nu) - np.eye(Nc * nu, k=-nu)
        Rbar = np.kron(np.eye(Nc), np.diag(self.R))
        # Moves after Nc repeat the last: weight the last move's reference term N - Nc + 1 times.
        reps = np.ones(Nc)
        reps[-1] = N - Nc + 1
        Rubar = np.kron(np.diag(reps), np.diag(self.Ru))
        H = Gam.T @ Qbar @ Gam + Dd.T @ Rbar @ Dd + Rubar
        self._H = 0.5 * (H + H.T)
        self._Qbar, self._Dd, self._Rbar, self._Rubar = Qbar, Dd, Rbar, Rubar
        # The linear term's pieces, built once per model: g = GamTQ e - DdTR E - Rubar U_ref.
        self._GamTQ = Gam.T @ Qbar
        self._DdTR = Dd.T @ Rbar
        self._H_factor = cho_factor(self._H)
        if self._built:
            self._UpdateProgram()
        else:
            self._Build()

    def _UpdateProgram(self):
        """A new model into the program built once: the cost's Hessian and the output rows'
        coefficients are updated in place (their bounds are set at every solve)."""
        self._cost.evaluator().UpdateCoefficients(self._H, np.zeros(self.Nc * self.nu))
        if self._output is not None:
            n = self.N * self.ny
            self._output.evaluator().UpdateCoefficients(self._Gam, np.full(n, -np.inf), np.full(n, np.inf))
            self._Gam_out = self._Gam[self._output_rows]

    def _Build(self):
        prog = MathematicalProgram()
        U = prog.NewContinuousVariables(self.Nc * self.nu, "U")
        self._cost = prog.AddQuadraticCost(self._H, np.zeros(len(U)), U, is_convex=True)
        lb = np.tile(self.u_min, self.Nc)
        ub = np.tile(self.u_max, self.Nc)
        self._box = prog.AddBoundingBoxConstraint(lb, ub, U)
        self._general = None
        if self.G_u is not None:
            G = np.kron(np.eye(self.Nc), self.G_u)
            g = np.tile(self.g_u, self.Nc)
            self._general = prog.AddLinearConstraint(G, np.full(len(g), -np.inf), g, U)
        self._output = None
        if self.y_min is not None or self.y_max is not None:
            n = self.N * self.ny
            self._output = prog.AddLinearConstraint(self._Gam, np.full(n, -np.inf), np.full(n, np.inf), U)
        self._prog, self._U = prog, U
        self._U_lb, self._U_ub = lb, ub
        self._general_stale = True
        if self._output is not None:
            lo_y = np.tile(self.y_min, self.N) if self.y_min is not None else np.full(self.N * self.ny, -np.inf)
            hi_y = np.tile(self.y_max, self.N) if self.y_max is not None else np.full(self.N * self.ny, np.inf)
            self._output_rows = np.nonzero(np.isfinite(lo_y) | np.isfinite(hi_y))[0]
            self._Gam_out = self._Gam[self._output_rows]  # the rows with a finite bound
        self._built = True

    def SetGeneralConstraints(self, G_u, g_u):
        """Replaces G_u u <= g_u (same number of rows); the program's constraint is updated
        when the solver is next called."""
        self.G_u, self.g_u = np.asarray(G_u, float), np.asarray(g_u, float)
        self._general_stale = True

    def _UpdateProgramGeneral(self):
        if self._general is not None and self._general_stale:
            G = np.kron(np.eye(self.Nc), self.G_u)
            g = np.tile(self.g_u, self.Nc)
            self._general.evaluator().UpdateCoefficients(G, np.full(len(g), -np.inf), g)
        self._general_stale = False

    def _Feasible(self, U, lo, hi) -> bool:
        """Whether moves U (flat) satisfy every constraint (to a 1e-9 relative margin)."""
        tol = 1e-9
        lb, ub = self._U_lb, self._U_ub
        if np.any(U < lb - tol * (1.0 + np.abs(lb))) or np.any(U > ub + tol * (1.0 + np.abs(ub))):
            return False
        if self.G_u is not None:
            lhs = U.reshape(self.Nc, self.nu) @ self.G_u.T
            if np.any(lhs > self.g_u + tol * (1.0 + np.abs(self.g_u))):
                return False
        if self._output is not None:
            rows = self._output_rows
            y = self._Gam_out @ U
            if np.any(y < lo[rows] - tol * (1.0 + np.abs(lo[rows]))) or np.any(y > hi[rows] + tol * (1.0 + np.abs(hi[rows]))):
                return False
        return True

    def CondensedMatrices(self) -> dict:
        """The condensed QP's matrices (after SetModel): outputs y = Phi x0 + Gam U + W w; cost
        1/2 U' H U + g' U with g = GamTQ e - DdTR E - Rubar U_ref (module docstring)."""
        return {"Phi": self._Phi, "Gam": self._Gam, "W": self._W, "H": self._H, "GamTQ": self._GamTQ,
                "DdTR": self._DdTR, "Rubar": self._Rubar}

    def Predict(self, x0, U, w=None):
        """Outputs y[1..N] (N x ny) for moves U (Nc x nu)."""
        w = np.zeros(self.nx) if w is None else w
        y = self._Phi @ x0 + self._Gam @ np.ravel(U) + self._W @ w
        return y.reshape(self.N, self.ny)

    # ---- solve ------------------------------------------------------------------------------
    def Solve(self, x0, r, u_prev, w=None, u_ref=None) -> MpcSolution:
        """One MPC step. Does not mutate its arguments.

        Args:
            x0: current state; r: output reference (ny, or N x ny); u_prev: the input applied last;
            w: affine term of the model (nx); u_ref: reference input for the Ru term.
        """
        assert self._built, "SetModel first"
        x0 = np.asarray(x0, float)
        w = np.zeros(self.nx) if w is None else np.asarray(w, float)
        u_prev = np.asarray(u_prev, float)
        u_ref = np.zeros(self.nu) if u_ref is None else np.asarray(u_ref, float)
        R_traj = np.broadcast_to(np.asarray(r, float), (self.N, self.ny)).ravel()
        free = self._Phi @ x0 + self._W @ w  # outputs with U = 0
        e = free - R_traj
        E = np.zeros(self.Nc * self.nu)
        E[: self.nu] = u_prev
        t0 = time.perf_counter()
        g = self._GamTQ @ e - self._DdTR @ E - self._Rubar @ np.tile(u_ref, self.Nc)
        lo = hi = None
        if self._output is not None:
            n = self.N * self.ny
            lo = np.full(n, -np.inf) if self.y_min is None else np.tile(self.y_min, self.N) - free
            hi = np.full(n, np.inf) if self.y_max is None else np.tile(self.y_max, self.N) - free
        ok = False
        self.last_method = None
        if not self.force_failure:
            # The QP is convex: when its unconstrained minimizer -H^-1 g satisfies every
            # constraint, it is the constrained optimum too, exactly; the solver is not needed.
            U_free = cho_solve(self._H_factor, -g)
            if self._Feasible(U_free, lo, hi):
                ok, self.last_method = True, "unconstrained"
                U_opt = U_free
                cost = float(0.5 * U_free @ self._H @ U_free + g @ U_free)
            else:
                self._cost.evaluator().UpdateCoefficients(self._H, g)
                if self._output is not None:
                    self._output.evaluator().UpdateLowerBound(lo)
                    self._output.evaluator().UpdateUpperBound(hi)
                self._UpdateProgramGeneral()
                guess = None
                if self._prev_plan is not None:
                    guess = np.vstack([self._prev_plan[1:], self._prev_plan[-1:]]).ravel()
                result = self._solver.Solve(self._prog, guess, self._options)
                ok = result.is_success()
                if ok:
                    self.last_method = self._solver_name
                    U_opt = result.GetSolution(self._U)
                    cost = float(result.get_optimal_cost())
        dt = time.perf_counter() - t0
        if ok:
            plan = U_opt.reshape(self.Nc, self.nu)
            status = STATUS_OPTIMAL
        elif self._prev_plan is not None:
            plan = np.vstack([self._prev_plan[1:], self._prev_plan[-1:]])
            status, cost = STATUS_FALLBACK, float("nan")
        else:
            plan = np.tile(u_ref, (self.Nc, 1))
            status, cost = STATUS_NO_PLAN, float("nan")
        self._prev_plan = plan
        return MpcSolution(plan[0].copy(), plan.copy(), status, dt, cost)

    def Reset(self):
        self._prev_plan = None
