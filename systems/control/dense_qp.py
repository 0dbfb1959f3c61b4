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
answer is the whole QP's optimum (H > 0: one optimum; the rows left out are inactive at it). The
screen is one compiled pass over the rows (`screen_rows`; numba, with daqp the `fast` extra), and so
are the copies of the free variables' problem and of the screened rows that daqp is given
(`free_problem`, `near_problem`: 0.41-0.44 to 0.37-0.40 ms a pace's SolveDaqp in the loop).
Measured on the walking leg MPC's QPs (120 variables, 400 + 40 rows; a pace and a trot on
sand): 72-114 variables free, 4-42 of ~420 rows near their bounds at the shifted plan, 0.5 more
daqp calls per QP, the same solutions to 3e-14; daqp's call 0.07-0.14 ms against 0.18-0.28 ms over
every row (its set-up is linear in the rows), ~20x faster than OSQP through Drake
(shared/DRAKE_NOTES.md). daqp is the `fast` extra; without it the MPC falls back to its
reference solver (LinearMpc).
"""

import dataclasses
import math

import numpy as np

try:  # numba is the `fast` extra (with daqp); without it the screen is plain Python (slow, same results)
    from numba import njit
except ImportError:  # pragma: no cover - exercised where numba is absent
    def njit(*args, **kwargs):
        return (lambda f: f) if not args or not callable(args[0]) else args[0]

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


USED, NEAR, INFEASIBLE = 1, 2, -1  # screen_rows' row states (0: a row no free variable touches, or unbounded)


@njit(cache=True)
def screen_rows(A, lo, hi, free, x, start, screen, lo_out, hi_out, state):
    """One pass over the rows of A (m x n): each row's bounds less its fixed variables' part
    (x: their values, 0 elsewhere) into lo_out, hi_out, and its state: INFEASIBLE (only fixed
    variables, out of its bounds), 0 (no free variable, or unbounded), USED, or NEAR (used, and
    its slack at `start` (n, the warm start; None: every used row) at most `screen` of its
    magnitude |A_r| |start| + |bound|). Returns the NEAR rows' count."""
    m, n = A.shape
    count = 0
    for r in range(m):
        shift, ax, mag, touched = 0.0, 0.0, 0.0, False
        for c in range(n):
            a = A[r, c]
            if a == 0.0:
                continue
            if free[c]:
                touched = True
                if start is not None:
                    ax += a * start[c]
                    mag += abs(a * start[c])
            else:
                shift += a * x[c]
        l, h = lo[r] - shift, hi[r] - shift
        lo_out[r], hi_out[r] = l, h
        if not touched:
            state[r] = INFEASIBLE if (l > 1e-9 * (1 + abs(l)) or h < -1e-9 * (1 + abs(h))) else 0
            continue
        if not (math.isfinite(l) or math.isfinite(h)):
            state[r] = 0
            continue
        state[r] = USED
        if start is None or min(h - ax, ax - l) <= screen * (mag + min(abs(h), abs(l))):
            state[r] = NEAR
            count += 1
    return count


@njit(cache=True)
def late_rows(A, lo, hi, free, xf, state, tol):
    """The USED rows that the solution xf (over the free variables; the fixed ones at 0) violates
    by more than `tol` become NEAR; returns how many did."""
    m, n = A.shape
    late = 0
    for r in range(m):
        if state[r] != USED:
            continue
        ax, k = 0.0, 0
        for c in range(n):
            if free[c]:
                ax += A[r, c] * xf[k]
                k += 1
        if ax > hi[r] + tol or ax < lo[r] - tol:
            state[r] = NEAR
            late += 1
    return late


@njit(cache=True)
def free_problem(H, g, lb, ub, free, x, held, H_out, f_out, bl_out, bu_out):
    """The QP over the free variables: H_out = H[free][:, free], f_out = g[free] (plus
    H[free][:, fixed] x[fixed] when `held`: fixed at nonzero values), their bounds clipped to
    daqp's infinity into the first entries of bl_out, bu_out."""
    n, k = free.shape[0], 0
    for r in range(n):
        if not free[r]:
            continue
        acc, j = g[r], 0
        for c in range(n):
            if free[c]:
                H_out[k, j] = H[r, c]
                j += 1
            elif held:
                acc += H[r, c] * x[c]
        f_out[k] = acc
        bl_out[k] = min(max(lb[r], -DAQP_INFINITY), DAQP_INFINITY)
        bu_out[k] = min(max(ub[r], -DAQP_INFINITY), DAQP_INFINITY)
        k += 1


@njit(cache=True)
def near_problem(A, lo, hi, free, state, A_out, bl_out, bu_out, start):
    """The NEAR rows (`state`) over the free variables into A_out's first rows, their bounds
    (less the fixed variables' part: lo, hi from screen_rows) clipped to daqp's infinity into
    bl_out, bu_out from `start` on; returns how many."""
    m, n = A.shape
    k = 0
    for r in range(m):
        if state[r] != NEAR:
            continue
        j = 0
        for c in range(n):
            if free[c]:
                A_out[k, j] = A[r, c]
                j += 1
        bl_out[start + k] = min(max(lo[r], -DAQP_INFINITY), DAQP_INFINITY)
        bu_out[start + k] = min(max(hi[r], -DAQP_INFINITY), DAQP_INFINITY)
        k += 1
    return k


def WarmDaqp() -> None:
    """Loads (or compiles) the screen's kernels and daqp by solving a 2-variable QP with and without a
    warm start, its one row screened out and brought back: a controller calls this at set-up, so
    that its first constrained tick does not pay numba's load (~8 ms a process, measured; a
    compilation without the cache, ~1 s)."""
    qp = DenseQp(np.eye(2), -np.ones(2), np.full(2, -np.inf), np.full(2, np.inf), np.ones((1, 2)), np.full(1, -np.inf),
                 np.ones(1))
    SolveDaqp(qp, np.full(2, -10.0))
    SolveDaqp(qp)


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
    n_free = int(free.sum())
    held = x[fixed].any()  # fixed at nonzero values (a swing foot's force is held at zero: not)
    start = None if guess is None else np.asarray(guess, float)
    m = len(qp.lo)
    lo, hi, state = np.empty(m), np.empty(m), np.empty(m, np.int64)
    screen_rows(qp.A, qp.lo, qp.hi, free, x, start if screen > 0.0 else None, screen, lo, hi, state)
    if np.any(state == INFEASIBLE):
        return DaqpResult(x, False, -1, 0, (n_free, 0))  # a row of fixed variables alone fails
    if n_free == 0:
        return DaqpResult(x, True, 1, 0, (0, 0))
    H, f = np.empty((n_free, n_free)), np.empty(n_free)
    bl, bu = np.empty(n_free + m), np.empty(n_free + m)  # the free variables' bounds, then the rows'
    free_problem(qp.H, qp.g, qp.lb, qp.ub, free, x, held, H, f, bl, bu)
    A = np.empty((m, n_free))
    start_free = None if start is None else np.ascontiguousarray(start[free])
    iterations, solves = 0, 0
    while True:
        solves += 1
        k = near_problem(qp.A, lo, hi, free, state, A, bl, bu, n_free)
        rows = n_free + k
        xf, _, exitflag, info = daqp.solve(H, f, A[:k], bu[:rows], bl[:rows], np.zeros(rows, dtype=np.int32),
                                           primal_tol=primal_tol, iter_limit=iter_limit, primal_start=start_free)
        iterations += int(info["iterations"])
        if not np.any(state == USED):
            break
        if not (exitflag == 1 or exitflag == 2):
            state[state == USED] = NEAR  # the screened QP failed: the whole one decides
            continue
        if late_rows(qp.A, lo, hi, free, xf, state, primal_tol) == 0:
            break
    x[free] = xf
    return DaqpResult(x, exitflag == 1 or exitflag == 2, int(exitflag), iterations, (n_free, k), solves)
