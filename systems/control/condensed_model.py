"""The condensed prediction of a discrete LTI model (LinearMpc's module docstring states it): the
immutable `CondensedModel` that LeafSystems keep in their Context and share, and the zero-order
hold that discretizes a continuous model for it. Pure data and functions, no solver.
"""

import dataclasses

import numpy as np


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


def zoh_discretize(A_c: np.ndarray, B_c: np.ndarray, T: float):
    """Zero-order-hold discretization (exact, by the matrix exponential of [[A, B], [0, 0]])."""
    from scipy.linalg import expm

    n, m = B_c.shape
    blk = np.zeros((n + m, n + m))
    blk[:n, :n], blk[:n, n:] = A_c, B_c
    E = expm(blk * T)
    return E[:n, :n], E[:n, n:]
