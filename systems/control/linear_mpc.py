"""LinearMpc: a condensed linear MPC on Drake's MathematicalProgram (Section III-B, eq. 11).

Model (discrete LTI, zero-order hold at the controller period T):
    x[k+1] = A x[k] + B u[k] + w,    y[k] = C x[k] + D u[k]
with w a known affine term (gravity, an estimated disturbance). Prediction horizon N, control
horizon Nc: the decision is the first Nc moves U = [u0 .. u_{Nc-1}]; moves Nc..N-1 equal the
last one. Cost (eq. 11), tracking plus input rate:
    sum_{k=1..N} |y[k] - r|^2_Q  +  sum_{k=0..Nc-1} |u[k] - u[k-1]|^2_R  (+ |u - u_ref|^2_Ru)
with u[-1] the input applied last. Constraints: input bounds, output bounds on y[1..N], and
general linear constraints G_u u[k] <= g_u on every move.

Two layers:
- pure, for LeafSystems that keep what changes in their Context: `Condense(A, B, C, D)` gives an
  immutable `CondensedModel` (the prediction matrices, H and its Cholesky factor), and
  `SolveWith(model, x0, r, u_prev, plan=...)` one step from it, with the last plan (warm start,
  fallback) passed in and the new one returned: nothing of the run is kept in the object;
- convenient, for scripts and analysis: `SetModel` keeps one model and `Solve` the last plan.
Each solve first takes the unconstrained minimizer U = -H^-1 g (one back-substitution; with inputs
whose bounds coincide, such as a swing foot's zero force, the minimizer over the others with those
held): the QP is convex, so when U satisfies every constraint it is the optimum, exactly, and the
solver is skipped. Otherwise one MathematicalProgram, built once, gets the model's cost Hessian and
output rows (when its model changed), the linear cost term and the bounds in place, and the reused
solver starts from the shifted last plan. The program is scratch: every coefficient it is solved
with is set from the call's arguments. A failed solve returns the shifted previous plan (`status`
says which) and never raises.
"""

import copy
import dataclasses
import time

import numpy as np
from pydrake.solvers import ClarabelSolver, MathematicalProgram, OsqpSolver, SolverOptions
from scipy.linalg.lapack import dpotrf, dpotrs

from locosoil.systems.control.condensed_model import CondensedModel, WarmCondense, _frozen, _sealed, condense_state_output
from locosoil.systems.control.dense_qp import ProgramQpReader, SolveDaqp, WarmDaqp, daqp_available

STATUS_OPTIMAL = 0
STATUS_FALLBACK = 1  # the solver failed; the shifted previous plan was used
STATUS_NO_PLAN = 2  # the solver failed on the first solve; the reference input was used


@dataclasses.dataclass
class MpcHorizon:
    period: float = 0.02  # s, controller sampling time (Table II)
    prediction: int = 10  # steps (Table II)
    control: int = 3  # steps (Table II)


@dataclasses.dataclass
class MpcSolution:
    u: np.ndarray  # the first move, to apply now
    plan: np.ndarray  # Nc x nu, the moves (pass it as the next solve's `plan`)
    status: int
    solve_time: float  # s
    cost: float
    method: str = None  # "unconstrained", "osqp", "clarabel" or "daqp": what gave the plan; None: fallback
    iterations: int = 0  # the solver's iterations (0: unconstrained or fallback)


class LinearMpc:
    """Condensed linear MPC; see the module docstring. Weights, bounds and the solver are fixed
    at construction; models, plans and general constraints are arguments of `SolveWith`.

    Args:
        nx, nu, ny: sizes.
        horizon: MpcHorizon.
        Q: ny x ny (or ny vector) tracking weight; R: nu (rate weight); Ru: nu (weight on
            u - u_ref, may be 0).
        u_min, u_max: input bounds (nu, may be +-inf); y_min, y_max: output bounds (ny).
        G_u, g_u: general linear constraints G_u u <= g_u on each move (or None); their row
            count is fixed, their values may change per solve.
        solver: "osqp", "clarabel" (through Drake) or "daqp" (the program's own QP, read back by
            `dense_qp`, its fixed variables removed; without the daqp package, osqp).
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
        if solver == "daqp" and not daqp_available():
            solver = "osqp"
        self._solver_name = solver
        self._solver = ClarabelSolver() if solver == "clarabel" else OsqpSolver()
        self._options = SolverOptions()  # OSQP's, whatever the solver: WithSolver("osqp") uses them too
        sid = OsqpSolver.id()
        self._options.SetOption(sid, "polishing", 0)
        self._options.SetOption(sid, "eps_abs", float(tolerance))
        self._options.SetOption(sid, "eps_rel", float(tolerance))
        self._options.SetOption(sid, "max_iter", 20000)
        self._options.SetOption(sid, "verbose", 0)
        # The constant pieces of the condensed cost.
        N, Nc = self.N, self.Nc
        self._Qbar = np.kron(np.eye(N), self.Q)
        self._Dd = np.eye(Nc * nu) - np.eye(Nc * nu, k=-nu)  # first differences over Nc moves
        self._Rbar = np.kron(np.eye(Nc), np.diag(self.R))
        reps = np.ones(Nc)
        reps[-1] = N - Nc + 1  # moves after Nc repeat the last: its reference term counts N - Nc + 1 times
        self._Rubar = np.kron(np.diag(reps), np.diag(self.Ru))
        # The model-independent part of the Hessian and the rate term's map, formed once: they cost
        # two (Nc nu)^3 products per condensing (0.4 ms of the walking leg MPC's 1 ms, single-threaded).
        self._DdTR = _frozen(self._Dd.T @ self._Rbar)
        self._H_const = self._DdTR @ self._Dd + self._Rubar
        self._Rubar = _frozen(self._Rubar)
        self._Q_diag = np.ascontiguousarray(np.diag(self.Q)) if np.count_nonzero(self.Q - np.diag(np.diag(self.Q))) == 0 else None
        self._U_lb, self._U_ub = np.tile(self.u_min, Nc), np.tile(self.u_max, Nc)
        n = N * ny
        self._y_lo = np.tile(self.y_min, N) if self.y_min is not None else np.full(n, -np.inf)
        self._y_hi = np.tile(self.y_max, N) if self.y_max is not None else np.full(n, np.inf)
        self._output_rows = np.nonzero(np.isfinite(self._y_lo) | np.isfinite(self._y_hi))[0]
        self._has_output = len(self._output_rows) > 0  # an output with a finite bound somewhere
        # Scratch: the program (built at the first solver call) and the model loaded into it.
        self._prog = self._loaded = None
        self._reader = self._reader_prog = None  # daqp: the scratch program's QP reader
        # The convenience layer's model and last plan (SetModel / Solve), unused by SolveWith.
        self.model, self._prev_plan = None, None
        self.force_failure = False  # convenience layer: the next Solve calls fail
        self.last_method = None  # convenience layer: what gave the last Solve's plan

    # ---- model ------------------------------------------------------------------------------
    def Condense(self, A, B, C, D=None) -> CondensedModel:
        """The CondensedModel of (A, B, C, D) (pure)."""
        A, B, C = (np.asarray(M, float) for M in (A, B, C))
        D = np.zeros((self.ny, self.nu)) if D is None else np.asarray(D, float)
        N, Nc, nx, nu, ny = self.N, self.Nc, self.nx, self.nu, self.ny
        # x[k+1] = A^(k+1) x0 + sum_{i<=k} A^(k-i) (B u[min(i, Nc-1)] + w), k = 0..N-1, condensed from
        # the powers A^m and A^m B: compiled (condensed_model.condense_state_output) where y = x and Q
        # is diagonal (both MPCs; the same products, bit-identical), else in numpy.
        if self._Q_diag is not None and C.shape == (nx, nx) and np.array_equal(C, np.eye(nx)) and not D.any():
            Phi, W, Gam = np.empty((N * ny, nx)), np.empty((N * ny, nx)), np.empty((N * ny, Nc * nu))
            GamTQ, H = np.empty((Nc * nu, N * ny)), np.empty((Nc * nu, Nc * nu))
            condense_state_output(np.ascontiguousarray(A), np.ascontiguousarray(B), N, Nc, self._Q_diag, self._H_const,
                                  Phi, W, Gam, GamTQ, H)
        else:
            Phi, W, Gam, GamTQ, H = self._CondenseNumpy(A, B, C, D)
        c, info = dpotrf(H, lower=False, clean=False)  # LAPACK's Cholesky (cho_factor less its checks)
        if info != 0:
            raise np.linalg.LinAlgError(f"Condense: the condensed Hessian is not positive definite (dpotrf info {info})")
        return CondensedModel(
            A=_frozen(A), B=_frozen(B), C=_frozen(C), D=_frozen(D), Phi=_sealed(Phi), Gam=_sealed(Gam),
            W=_sealed(W), H=_sealed(H), H_factor=(_sealed(c), False), GamTQ=_sealed(np.ascontiguousarray(GamTQ)),
            DdTR=self._DdTR, Rubar=self._Rubar)

    def _CondenseNumpy(self, A, B, C, D):
        """Condense's (Phi, W, Gam, GamTQ, H) in numpy, for any C, D and Q: Gam's block (k, j) is
        A^(k-j) B for a move j < Nc-1 (0 above the diagonal) and sum_{m<=k-Nc+1} A^m B for the last
        move (it repeats to the horizon's end)."""
        N, Nc, nx, nu, ny = self.N, self.Nc, self.nx, self.nu, self.ny
        Ap = np.empty((N + 1, nx, nx))
        Ap[0] = np.eye(nx)
        for m in range(N):
            Ap[m + 1] = A @ Ap[m]
        AmB = np.concatenate([np.zeros((1, nx, nu)), Ap[:N] @ B])  # [0, B, A B, ...]
        G4 = AmB[np.maximum(np.arange(N)[:, None] - np.arange(Nc)[None, :] + 1, 0)]  # (N, Nc, nx, nu)
        G4[:, Nc - 1] = np.concatenate([np.zeros((Nc - 1, nx, nu)), np.cumsum(AmB[1:], axis=0)[:N - Nc + 1]])
        P4, W4 = Ap[1:], np.cumsum(Ap[:N], axis=0)
        if not (C.shape == (nx, nx) and np.array_equal(C, np.eye(nx))):  # y = x (both MPCs): no C products
            G4, P4, W4 = C @ G4, C @ P4, C @ W4
        if D.any():  # y[k+1] = C x[k+1] + D u[k+1]
            G4[np.arange(N), np.minimum(np.arange(N) + 1, Nc - 1)] += D
        Phi, W = P4.reshape(N * ny, nx), W4.reshape(N * ny, nx)
        Gam = G4.transpose(0, 2, 1, 3).reshape(N * ny, Nc * nu)
        # Qbar = blkdiag(Q, ..., Q): Gam' Qbar is Gam' scaled by Q's diagonal (or by Q per block).
        if self._Q_diag is not None:
            GamTQ = Gam.T * np.tile(self._Q_diag, N)
        else:
            GamTQ = (self.Q.T @ Gam.reshape(N, ny, -1)).reshape(N * ny, -1).T  # (Qbar' Gam)'
        H = GamTQ @ Gam + self._H_const
        return Phi, W, Gam, GamTQ, 0.5 * (H + H.T)

    def SetModel(self, A, B, C, D=None):
        """Convenience layer: condenses (A, B, C, D) and keeps it for `Solve`."""
        self.model = self.Condense(A, B, C, D)

    @property
    def C(self):
        """The output matrix of SetModel's model (None before one is set)."""
        return None if self.model is None else self.model.C

    def WithModel(self, model: CondensedModel) -> "LinearMpc":
        """A copy with the same weights and bounds whose convenience model is `model` (its own
        scratch program, no plan): e.g. a controller's MPC at the model of one Context."""
        other = copy.copy(self)
        other.model, other._prev_plan = model, None
        other._prog = other._loaded = other._reader = other._reader_prog = None
        other.force_failure, other.last_method = False, None
        return other

    def WithSolver(self, solver: str) -> "LinearMpc":
        """A copy with the same weights and bounds solved by `solver` (its own scratch program)."""
        other = self.WithModel(self.model)
        if solver == "daqp" and not daqp_available():
            raise ValueError("solver daqp: the daqp package is not installed (the `fast` extra)")
        other._solver_name = solver
        other._solver = ClarabelSolver() if solver == "clarabel" else OsqpSolver()
        return other

    def CondensedMatrices(self, model: CondensedModel = None) -> dict:
        """The condensed QP's matrices (module docstring) of `model` (default: SetModel's)."""
        m = model or self.model
        return {"Phi": m.Phi, "Gam": m.Gam, "W": m.W, "H": m.H, "GamTQ": m.GamTQ, "DdTR": m.DdTR,
                "Rubar": m.Rubar}

    def Predict(self, x0, U, w=None, model: CondensedModel = None):
        """Outputs y[1..N] (N x ny) for moves U (Nc x nu)."""
        m = model or self.model
        w = np.zeros(self.nx) if w is None else w
        y = m.Phi @ x0 + m.Gam @ np.ravel(U) + m.W @ w
        return y.reshape(self.N, self.ny)

    # ---- the program (scratch) ------------------------------------------------------------------
    def Prepare(self, H=None, Gam=None):
        """Builds the scratch program (and daqp's reader of it) now, with H and Gam as its first
        coefficients (default: identity and zeros): a controller calls this at construction, so its
        first solve does not pay the set-up (24 ms, a deadline miss in a trot, measured)."""
        n = self.Nc * self.nu
        H = np.eye(n) if H is None else H
        Gam = np.zeros((self.N * self.ny, n)) if Gam is None else Gam
        prog = MathematicalProgram()
        U = prog.NewContinuousVariables(n, "U")
        self._cost = prog.AddQuadraticCost(H, np.zeros(len(U)), U, is_convex=True)
        self._box = prog.AddBoundingBoxConstraint(self._U_lb, self._U_ub, U)
        self._general = None
        if self.G_u is not None:  # the constructor's G_u fixes the row count
            # One binding per move, on that move's inputs: G_u u_j <= g_u (its coefficients, the
            # same for every move, updated per solve: 10 small updates cost a third of one
            # block-diagonal (Nc r) x (Nc nu) update, measured).
            r, nu = len(self.g_u), self.nu
            self._general = [prog.AddLinearConstraint(np.zeros((r, nu)), np.full(r, -np.inf), np.zeros(r),
                                                      U[j * nu:(j + 1) * nu]) for j in range(self.Nc)]
        self._output = None
        if self._has_output:  # only the bounded outputs' rows (an unbounded row is no constraint)
            n = len(self._output_rows)
            self._output = prog.AddLinearConstraint(Gam[self._output_rows], np.full(n, -np.inf), np.full(n, np.inf), U)
        self._prog, self._U, self._loaded = prog, U, None
        WarmCondense()  # and the condensing's kernel loaded
        if self._solver_name == "daqp":
            self._reader, self._reader_prog = ProgramQpReader(prog), prog
            WarmDaqp()

    def _Program(self, model: CondensedModel, G_u, g_u):
        """The program, with `model`'s Hessian and output rows and the general constraints
        (G_u, g_u) loaded (each only when it differs from what is loaded)."""
        if self._prog is None:
            self.Prepare(model.H, model.Gam)
        if self._loaded is not model:  # (the cost's Hessian: SolveWith sets it with the linear term)
            if self._output is not None:
                n = len(self._output_rows)
                self._output.evaluator().UpdateCoefficients(model.Gam[self._output_rows], np.full(n, -np.inf),
                                                            np.full(n, np.inf))
            self._loaded = model
        if self._general is not None:  # per-solve data (the leg MPC's torque rows change every tick)
            lo = np.full(len(g_u), -np.inf)
            for binding in self._general:
                binding.evaluator().UpdateCoefficients(G_u, lo, g_u)
        return self._prog

    def _Feasible(self, model, U, lo, hi, G_u, g_u, lb=None, ub=None) -> bool:
        """Whether moves U (flat) satisfy every constraint (to a 1e-9 relative margin)."""
        tol = 1e-9
        lb = self._U_lb if lb is None else lb
        ub = self._U_ub if ub is None else ub
        if np.any(U < lb - tol * (1.0 + np.abs(lb))) or np.any(U > ub + tol * (1.0 + np.abs(ub))):
            return False
        if G_u is not None:
            lhs = U.reshape(self.Nc, self.nu) @ G_u.T
            if np.any(lhs > g_u + tol * (1.0 + np.abs(g_u))):
                return False
        if self._has_output:
            rows = self._output_rows
            y = model.Gam[rows] @ U
            if np.any(y < lo[rows] - tol * (1.0 + np.abs(lo[rows]))) or np.any(y > hi[rows] + tol * (1.0 + np.abs(hi[rows]))):
                return False
        return True

    # ---- solve ------------------------------------------------------------------------------
    def SolveWith(self, model: CondensedModel, x0, r, u_prev, w=None, u_ref=None, plan=None,
                  G_u=None, g_u=None, fail: bool = False, u_min=None, u_max=None, y_max=None) -> MpcSolution:
        """One MPC step from `model`; pure in everything but the scratch program.

        Args:
            model: a CondensedModel (from Condense).
            x0: current state; r: output reference (ny, or N x ny); u_prev: the input applied last;
            w: affine term of the model (nx); u_ref: reference input for the Ru term.
            plan: the last solve's plan (Nc x nu) or None: the solver's warm start and the
                fallback's source.
            G_u, g_u: this step's general constraints (default: the constructor's).
            fail: make this solve fail as a solver failure would (fault injection).
            u_min, u_max: this step's input bounds per move (Nc x nu; default the constructor's
                on every move): e.g. a contact schedule that bounds a swing foot's force to zero.
            y_max: this step's output upper bounds (ny, or N x ny; default the constructor's): only
                the outputs the constructor bounds are bounded (an infinite entry there stays
                unbounded), e.g. a sinkage bound raised to a foot's measured depth.
        """
        x0 = np.asarray(x0, float)
        w = np.zeros(self.nx) if w is None else np.asarray(w, float)
        u_prev = np.asarray(u_prev, float)
        u_ref = np.zeros(self.nu) if u_ref is None else np.asarray(u_ref, float)
        if G_u is not None and self.G_u is None:
            raise ValueError("SolveWith: G_u given to an MPC constructed without general constraints")
        G_u = self.G_u if G_u is None else np.array(G_u, float)
        g_u = self.g_u if g_u is None else np.array(g_u, float)
        if G_u is not None and G_u.shape != self.G_u.shape:
            raise ValueError(f"SolveWith: G_u is {G_u.shape}; the MPC was built for {self.G_u.shape} (rows fixed)")
        lb = self._U_lb if u_min is None else np.asarray(u_min, float).ravel()
        ub = self._U_ub if u_max is None else np.asarray(u_max, float).ravel()
        R_traj = np.broadcast_to(np.asarray(r, float), (self.N, self.ny)).ravel()
        free = model.Phi @ x0 + model.W @ w  # outputs with U = 0
        e = free - R_traj
        E = np.zeros(self.Nc * self.nu)
        E[: self.nu] = u_prev
        t0 = time.perf_counter()
        g = model.GamTQ @ e - model.DdTR @ E - model.Rubar @ np.tile(u_ref, self.Nc)
        lo = hi = None
        if self._has_output:
            y_hi = self._y_hi
            if y_max is not None:
                y_hi = np.where(np.isfinite(y_hi), np.broadcast_to(np.asarray(y_max, float), (self.N, self.ny)).ravel(), y_hi)
            lo, hi = self._y_lo - free, y_hi - free
        ok, method, iterations = False, None, 0
        if not fail:
            # The QP is convex: when its unconstrained minimizer -H^-1 g satisfies every
            # constraint, it is the constrained optimum too, exactly; the solver is not needed.
            fixed = lb == ub  # e.g. a swing foot's force, bounded to zero
            if fixed.any():
                # The minimizer over the other moves with these held at their value: the QP less
                # the fixed variables (its own Cholesky factor, the free set changing per call).
                U_free = np.where(fixed, lb, 0.0)
                f = ~fixed
                rhs = -(g[f] + model.H[np.ix_(f, fixed)] @ U_free[fixed])
                c, info = dpotrf(model.H[np.ix_(f, f)], lower=False, clean=False)
                if info != 0:  # a principal block of H > 0 is positive definite: never
                    raise np.linalg.LinAlgError(f"SolveWith: the free moves' Hessian is not positive definite ({info})")
                U_free[f], info = dpotrs(c, rhs, lower=False)
            else:
                c, low = model.H_factor
                U_free, info = dpotrs(c, -g, lower=low)  # LAPACK's back-substitution (cho_solve less its checks)
            if self._Feasible(model, U_free, lo, hi, G_u, g_u, lb, ub):
                ok, method, U_opt = True, "unconstrained", U_free
                cost = float(0.5 * U_free @ model.H @ U_free + g @ U_free)
            else:
                prog = self._Program(model, G_u, g_u)
                self._box.evaluator().set_bounds(lb, ub)
                self._cost.evaluator().UpdateCoefficients(model.H, g, 0.0, True)  # H > 0 (Condense factors it)
                if self._output is not None:
                    self._output.evaluator().UpdateLowerBound(lo[self._output_rows])
                    self._output.evaluator().UpdateUpperBound(hi[self._output_rows])
                guess = None if plan is None else np.vstack([plan[1:], plan[-1:]]).ravel()
                ok, U_opt, cost, iterations = self._SolveProgram(prog, guess)
                method = self._solver_name if ok else None
        dt = time.perf_counter() - t0
        if ok:
            new_plan, status = U_opt.reshape(self.Nc, self.nu), STATUS_OPTIMAL
        elif plan is not None:  # the shifted last plan, within this call's bounds (a lifted foot: none)
            new_plan = np.clip(np.vstack([plan[1:], plan[-1:]]), lb.reshape(self.Nc, self.nu),
                               ub.reshape(self.Nc, self.nu))
            status, cost = STATUS_FALLBACK, float("nan")
        else:
            new_plan = np.tile(u_ref, (self.Nc, 1))
            status, cost = STATUS_NO_PLAN, float("nan")
        new_plan = np.array(new_plan)
        new_plan.setflags(write=False)  # kept in Contexts as the next warm start: shared, not mutated
        return MpcSolution(new_plan[0].copy(), new_plan, status, dt, cost, method, iterations)

    def _SolveProgram(self, prog, guess):
        """(success, U, cost, iterations) of the loaded program by this MPC's solver."""
        if self._solver_name == "daqp":
            if self._reader is None or self._reader_prog is not prog:
                self._reader, self._reader_prog = ProgramQpReader(prog), prog
            qp = self._reader.Read()
            r = SolveDaqp(qp, guess)
            return r.success, r.x, qp.cost(r.x), r.iterations
        result = self._solver.Solve(prog, guess, self._options)
        if not result.is_success():
            return False, None, float("nan"), 0
        details = result.get_solver_details()
        iterations = int(getattr(details, "iter", getattr(details, "iterations", 0)))
        return True, result.GetSolution(self._U), float(result.get_optimal_cost()), iterations

    def Solve(self, x0, r, u_prev, w=None, u_ref=None) -> MpcSolution:
        """Convenience layer: `SolveWith` on SetModel's model and the last Solve's plan. Does
        not mutate its arguments."""
        assert self.model is not None, "SetModel first"
        sol = self.SolveWith(self.model, x0, r, u_prev, w, u_ref, self._prev_plan, fail=self.force_failure)
        self._prev_plan, self.last_method = sol.plan, sol.method
        return sol

    def Reset(self):
        self._prev_plan = None
