"""The condensed prediction of a discrete LTI model (LinearMpc's module docstring states it): the
immutable `CondensedModel` that LeafSystems keep in their Context and share, and the zero-order
hold that discretizes a continuous model for it. Pure data and functions, no solver.
"""

import dataclasses

import numpy as np

try:  # numba is the `fast` extra; without it the kernel is plain Python (slow, same results)
    from numba import njit
except ImportError:  # pragma: no cover - exercised where numba is absent
    def njit(*args, **kwargs):
        return (lambda f: f) if not args or not callable(args[0]) else args[0]


def _frozen(a):
    a = np.array(a, float)
    a.setflags(write=False)
    return a


def _sealed(a):
    """`a` itself, made read-only (an array made here and not shared: no copy)."""
    a.setflags(write=False)
    return a


@dataclasses.dataclass(frozen=True, eq=False)
class CondensedModel:
    """The condensed prediction of one model (A, B, C, D): outputs over the horizon
    y = Phi x0 + Gam U + W w, cost 1/2 U' H U + g' U with g = GamTQ e - DdTR E - Rubar U_ref.
    Immutable (read-only arrays), so Contexts holding it may share it: a deep copy is itself."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    Phi: np.ndarray
    Gam: np.ndarray
    W: np.ndarray
    H: np.ndarray
    H_factor: tuple  # (c, lower) of H's Cholesky factor (LAPACK dpotrf; c's other triangle unread)
    GamTQ: np.ndarray
    DdTR: np.ndarray
    Rubar: np.ndarray

    def __deepcopy__(self, memo):
        return self

    def __copy__(self):
        return self


@njit(cache=True)
def condense_state_output(A, B, N, Nc, q, H_const, Phi, W, Gam, GamTQ, H):
    """LinearMpc.Condense's matrices of a model whose output is its state (y = x, Q = diag(q)),
    compiled, into the arrays given: with A^m and A^m B, Phi's block k = A^(k+1), W's = sum_{m<=k}
    A^m, Gam's block (k, j) = A^(k-j) B for a move j < Nc-1 (0 above the diagonal) and
    sum_{m<=k-Nc+1} A^m B for the last move (it repeats to the horizon's end), GamTQ = Gam' Qbar
    and H = GamTQ Gam + H_const, symmetrized."""
    nx, nu = B.shape
    Ap = np.empty((N + 1, nx, nx))
    Ap[0] = np.eye(nx)
    for m in range(N):
        Ap[m + 1] = A @ Ap[m]
    AmB = np.zeros((N + 1, nx, nu))  # [0, B, A B, ...]
    for m in range(N):
        AmB[m + 1] = Ap[m] @ B
    Gam[:, :] = 0.0
    Wk = np.zeros((nx, nx))
    last = np.zeros((nx, nu))  # sum_{m=1..k-Nc+2} AmB[m]
    for k in range(N):
        r = k * nx
        Phi[r:r + nx] = Ap[k + 1]
        Wk += Ap[k]
        W[r:r + nx] = Wk
        for j in range(Nc - 1):
            if k - j + 1 > 0:
                Gam[r:r + nx, j * nu:(j + 1) * nu] = AmB[k - j + 1]
        if k >= Nc - 1:
            last += AmB[k - Nc + 2]
            Gam[r:r + nx, (Nc - 1) * nu:Nc * nu] = last
    for c in range(Gam.shape[1]):
        for r in range(Gam.shape[0]):
            GamTQ[c, r] = Gam[r, c] * q[r % nx]
    Hp = GamTQ @ Gam
    n = Hp.shape[0]
    for r in range(n):
        for c in range(n):
            H[r, c] = 0.5 * ((Hp[r, c] + H_const[r, c]) + (Hp[c, r] + H_const[c, r]))


def WarmCondense() -> None:
    """Loads (or compiles) condense_state_output on a 1-state model: an MPC calls this at set-up, so
    that its first condensing does not pay numba's load."""
    one = np.ones((1, 1))
    condense_state_output(one, one, 2, 1, np.ones(1), one, np.empty((2, 1)), np.empty((2, 1)), np.empty((2, 1)),
                          np.empty((1, 2)), np.empty((1, 1)))


def zoh_discretize(A_c: np.ndarray, B_c: np.ndarray, T: float):
    """Zero-order-hold discretization (exact, by the matrix exponential of [[A, B], [0, 0]])."""
    from scipy.linalg import expm

    n, m = B_c.shape
    blk = np.zeros((n + m, n + m))
    blk[:n, :n], blk[:n, n:] = A_c, B_c
    E = expm(blk * T)
    return E[:n, :n], E[:n, n:]
