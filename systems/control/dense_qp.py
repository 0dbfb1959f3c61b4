"""The dense QP of a MathematicalProgram, and its solve by daqp (a dual active-set solver).

`DenseQp.FromProgram(prog)` reads the program's own costs and constraints (quadratic and linear
costs, bounding boxes, linear inequality and equality constraints) into
    minimize 1/2 x' H x + g' x   subject to   lb <= x <= ub,   lo <= A x <= hi
over the program's decision variables, in their order: the solver sees the QP the program holds,
never a second formulation written beside it.

`SolveDaqp(qp, guess)` removes the variables whose bounds coincide (a swing foot's force, held
at zero) and the rows only they touch, then solves the rest with daqp from the warm start
`guess`, first over the rows near their bounds there (slack at most SCREEN of the row's
magnitude): a row left out that the solution violates is added and the QP solved again, so the
answer is the whole QP's optimum (H > 0: one optimum; the rows left out are inactive at it). On
the walking leg MPC's QPs 4-42 of ~420 rows are near, 0.5 re-solves a QP, the same solutions to
3e-14, daqp ~25 % faster (its setup is linear in the rows). Measured on the walking leg MPC's QPs (120 variables, 48 of them fixed, 400 + 40 rows):
the QP less its fixed variables is 72 x 280 or smaller, and daqp solves it ~3x faster than the
full one and ~20x faster than OSQP through Drake (shared/DRAKE_NOTES.md). daqp is the `fast`
extra; without it the MPC falls back to its reference solver (LinearMpc).
"""

import dataclasses

import numpy as np

DAQP_INFINITY = 1e30  # daqp's bound for "unbounded"
FIXED_TOLERANCE = 0.0  # a variable is fixed when ub - lb <= this (m, N: the bounds coincide)
SCREEN = 0.25  # a row enters the first solve when its slack at the warm start is at most this share of
# its magnitude |A_r| |x0| + |bound| (0: every row)


@dataclasses.dataclass
class DenseQp:
    H: np.ndarray  # n x n, symmetric
    g: np.ndarray  # n
    lb: np.ndarray  # n, -inf where unbounded
    ub: np.ndarray  # n
    A: np.ndarray  # m x n
    lo: np.ndarray  # m
    hi: np.ndarray  # m

    @staticmethod
    def FromProgram(prog) -> "DenseQp":
        """The program's QP now (raises ValueError on a cost or constraint that is not a QP's)."""
        return ProgramQpReader(prog).Read()

    def cost(self, x) -> float:
        return float(0.5 * x @ self.H @ x + self.g @ x)

    def violation(self, x) -> float:
        """The largest violation of a bound or a row by x (0 when feasible)."""
        ax = self.A @ x
        v = [np.max(self.lb - x, initial=0.0), np.max(x - self.ub, initial=0.0),
             np.max(self.lo - ax, initial=0.0), np.max(ax - self.hi, initial=0.0)]
        return float(max(v))


class ProgramQpReader:
    """Reads a program's QP, again and again as its coefficients change: each binding's variable
    indices are found once (the program's bindings are fixed once it is built; its coefficients
    and bounds are read at each `Read`)."""

    def __init__(self, prog):
        costs = len(prog.GetAllCosts())
        constraints = len(prog.GetAllConstraints())
        self._quadratic = [self._Indices(prog, b) for b in prog.quadratic_costs()]
        self._linear = [self._Indices(prog, b) for b in prog.linear_costs()]
        self._boxes = [self._Indices(prog, b) for b in prog.bounding_box_constraints()]
        self._rows = [self._Indices(prog, b) for b in list(prog.linear_constraints())
                      + list(prog.linear_equality_constraints())]
        if len(self._quadratic) + len(self._linear) != costs or len(self._boxes) + len(self._rows) != constraints:
            raise ValueError("DenseQp: the program has a cost or constraint that is not a QP's")
        self._n = prog.num_vars()
        # Each row binding's place in A (its rows, its columns): A is filled block by block.
        self._row_slices, start = [], 0
        for e, _ in self._rows:
            m = e.num_constraints()
            self._row_slices.append(slice(start, start + m))
            start += m
        self._m = start

    @staticmethod
    def _Indices(prog, binding):
        i = np.asarray(prog.FindDecisionVariableIndices(binding.variables()))
        whole = len(i) == prog.num_vars() and np.array_equal(i, np.arange(len(i)))
        return binding.evaluator(), (slice(None) if whole else i)

    def Read(self) -> DenseQp:
        n = self._n
        H, g = np.zeros((n, n)), np.zeros(n)
        for e, i in self._quadratic:  # 1/2 x' Q x + b' x + c
            H[np.ix_(i, i) if not isinstance(i, slice) else i] += e.Q()
            g[i] += e.b()
        for e, i in self._linear:
            g[i] += e.a()
        lb, ub = np.full(n, -np.inf), np.full(n, np.inf)
        for e, i in self._boxes:
            lb[i], ub[i] = np.maximum(lb[i], e.lower_bound()), np.minimum(ub[i], e.upper_bound())
        A, lo, hi = np.zeros((self._m, n)), np.empty(self._m), np.empty(self._m)
        for (e, i), rows in zip(self._rows, self._row_slices):
            if isinstance(i, slice):
                A[rows] = e.GetDenseA()
            else:
                A[rows, i] = e.GetDenseA()
            lo[rows], hi[rows] = e.lower_bound(), e.upper_bound()
        # Drake keeps each QuadraticCost's Q symmetric ((Q + Q') / 2 of what it was given), so their
        # sum is symmetric as read: H is taken as it is.
        return DenseQp(H, g, lb, ub, A, lo, hi)


@dataclasses.dataclass
class DaqpResult:
    x: np.ndarray  # the solution over all variables (the fixed ones at their value)
    success: bool
    exitflag: int  # daqp's: 1 optimal; negative: infeasible, iteration limit, ...
    iterations: int
    size: tuple  # (variables, rows) of the QP daqp solved last, after the fixed variables left (and the screen)
    solves: int = 1  # daqp's calls: 1, and one more each time rows the screen left out were violated


def daqp_available() -> bool:
    try:
        import daqp  # noqa: F401
    except ImportError:
        return False
    return True


def SolveDaqp(qp: DenseQp, guess=None, primal_tol: float = 1e-6, iter_limit: int = 1000,
              screen: float = SCREEN) -> DaqpResult:
    """Solves `qp` with daqp, its fixed variables removed first and its rows screened at the warm
    start (see the module docstring). `guess` (n, or None: no screening): the primal warm start.
    `primal_tol` (the QP's units: N for the leg MPC's forces): daqp's constraint tolerance, also
    the violation that brings a screened-out row in."""
    import daqp

    fixed = qp.ub - qp.lb <= FIXED_TOLERANCE
    free = ~fixed
    x = np.where(fixed, qp.lb, 0.0)
    held = x[fixed].any()  # fixed at nonzero values (a swing foot's force is held at zero: not)
    shift = qp.A[:, fixed] @ x[fixed] if held else 0.0
    A = qp.A[:, free]
    lo, hi = qp.lo - shift, qp.hi - shift
    untouched = ~np.any(A != 0.0, axis=1)
    touched = ~untouched & (np.isfinite(lo) | np.isfinite(hi))
    if np.any(lo[untouched] > 1e-9 * (1 + np.abs(lo[untouched]))) or np.any(hi[untouched] < -1e-9 * (1 + np.abs(hi[untouched]))):
        return DaqpResult(x, False, -1, 0, (int(free.sum()), 0))  # a row of fixed variables alone fails
    A, lo, hi = A[touched], lo[touched], hi[touched]
    H = np.ascontiguousarray(qp.H[np.ix_(free, free)])
    f = np.ascontiguousarray(qp.g[free] + qp.H[np.ix_(free, fixed)] @ x[fixed] if held else qp.g[free])
    bu_x = np.clip(qp.ub[free], -DAQP_INFINITY, DAQP_INFINITY)
    bl_x = np.clip(qp.lb[free], -DAQP_INFINITY, DAQP_INFINITY)
    start = None if guess is None else np.ascontiguousarray(np.asarray(guess, float)[free])
    if free.sum() == 0:
        return DaqpResult(x, True, 1, 0, (0, 0))
    keep = np.ones(len(lo), bool)
    if start is not None and screen > 0.0:
        ax = A @ start
        keep = np.minimum(hi - ax, ax - lo) <= screen * (np.abs(A) @ np.abs(start) + np.minimum(np.abs(hi), np.abs(lo)))
    iterations, solves = 0, 0
    while True:
        solves += 1
        bu = np.concatenate([bu_x, np.clip(hi[keep], -DAQP_INFINITY, DAQP_INFINITY)])
        bl = np.concatenate([bl_x, np.clip(lo[keep], -DAQP_INFINITY, DAQP_INFINITY)])
        xf, _, exitflag, info = daqp.solve(H, f, np.ascontiguousarray(A[keep]), bu, bl, np.zeros(len(bu), dtype=np.int32),
                                           primal_tol=primal_tol, iter_limit=iter_limit, primal_start=start)
        iterations += int(info["iterations"])
        if keep.all():
            break
        if not (exitflag == 1 or exitflag == 2):
            keep[:] = True  # the screened QP failed: the whole one decides
            continue
        ax = A @ xf
        late = ~keep & ((ax > hi + primal_tol) | (ax < lo - primal_tol))
        if not late.any():
            break
        keep |= late
    x[free] = xf
    return DaqpResult(x, exitflag == 1 or exitflag == 2, int(exitflag), iterations, (int(free.sum()), int(keep.sum())),
                      solves)
