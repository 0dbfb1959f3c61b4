"""Modal analysis and the MPCs' closed loops: pure functions of LTI models.

- `Modes(model)`: eigenvalues, natural frequency, damping ratio and the states each mode moves.
- `IsControllable` / `IsObservable`: rank of the Kalman matrices (discrete or continuous, the
  same test), with a relative singular-value tolerance.
- `MpcFeedback(mpc)`: without active constraints the condensed MPC's first move is linear,
      u0 = Kx x0 + Ku u_prev + Kw w + Kr r + Kref u_ref,
  with the gains read from its QP (U* = -H^-1 g).
- `LegClosedLoop` / `ArmClosedLoop`: that law composed with an LTI model of the plant (the
  controller's own, or one built for another soil), with the disturbance observer, in deviation
  coordinates z = [x; u_prev; e], e = d - d_hat the observer's error:
      x+ = (A + B Kx) x + B Ku u_prev + B Ke e,   u_prev+ = Kx x + Ku u_prev + Ke e,   e+ = (1 - L) e.
"""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass
class Mode:
    eigenvalue: complex  # z (discrete) or s (continuous)
    s: complex  # continuous equivalent (1/s)
    frequency_hz: float  # |s| / 2 pi
    damping_ratio: float  # -Re(s) / |s| (1 for a real decaying mode, < 0 unstable)
    dominant_states: list  # (name, participation) of the states it moves most, largest first
    participation: np.ndarray = None  # every state's share (sums to 1)

    def to_json(self) -> dict:
        return {"eigenvalue": [self.eigenvalue.real, self.eigenvalue.imag], "s": [self.s.real, self.s.imag],
                "frequency_hz": self.frequency_hz, "damping_ratio": self.damping_ratio,
                "dominant_states": [[n, p] for n, p in self.dominant_states]}


def Modes(A: np.ndarray, state_names, time_step: float, top: int = 3, velocity_states=None) -> list:
    """The modes of x+ = A x (time_step > 0) or x_dot = A x (time_step = 0), one per eigenvalue
    (conjugate pairs once, the one with Im >= 0), least stable first.

    Participation of state i in a mode: |v_i| normalized to sum 1, with the velocity states
    (`velocity_states`, a mask; default none) divided by max(|s|, 1 rad/s), so that the shares
    are those of the mode's displacement shape: its dominant states are the ones it moves.
    """
    z, V = np.linalg.eig(A)
    vel = np.zeros(A.shape[0], bool) if velocity_states is None else np.asarray(velocity_states, bool)
    out = []
    for k in range(len(z)):
        if z[k].imag < -1e-12:
            continue
        if time_step > 0:
            s = np.log(z[k]) / time_step if z[k] != 0 else complex(-np.inf, 0)
        else:
            s = z[k]
        mag = abs(s)
        freq = mag / (2 * np.pi) if np.isfinite(mag) else float("inf")
        zeta = float(-s.real / mag) if mag > 0 and np.isfinite(mag) else (1.0 if not np.isfinite(mag) else 0.0)
        w = np.abs(V[:, k]) / np.where(vel, max(mag, 1.0) if np.isfinite(mag) else 1.0, 1.0)
        w = w / w.sum() if w.sum() > 0 else w
        order = np.argsort(-w)[:top]
        out.append(Mode(complex(z[k]), complex(s), float(freq), zeta,
                        [(state_names[i], float(w[i])) for i in order], w))
    key = (lambda m: -abs(m.eigenvalue)) if time_step > 0 else (lambda m: -m.eigenvalue.real)
    return sorted(out, key=key)


def VelocityStates(names) -> np.ndarray:
    """Mask of a plant's velocity states by name (MultibodyPlant's: `*_w`, `*_v`, trunk `w*`/`v*`)."""
    return np.array([n.endswith(("_w", "_v")) or n.split("_")[-1] in ("wx", "wy", "wz", "vx", "vy", "vz")
                     for n in names])


def SpectralRadius(A: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(A)))) if A.size else 0.0


def _rank(M: np.ndarray, rtol: float = 1e-9) -> int:
    sv = np.linalg.svd(M, compute_uv=False)
    return int(np.sum(sv > rtol * sv[0])) if sv.size and sv[0] > 0 else 0


def IsControllable(A, B, rtol: float = 1e-9) -> bool:
    """rank [B, AB, ..., A^(n-1) B] == n (scaled per block to keep the test well conditioned)."""
    n = A.shape[0]
    blocks, Ak = [], np.asarray(B, float)
    for _ in range(n):
        blocks.append(Ak / max(np.linalg.norm(Ak), 1e-300))
        Ak = A @ Ak
    return _rank(np.hstack(blocks), rtol) == n


def IsObservable(A, C, rtol: float = 1e-9) -> bool:
    return IsControllable(np.asarray(A).T, np.asarray(C).T, rtol)


@dataclasses.dataclass
class MpcGains:
    Kx: np.ndarray  # nu x nx
    Ku: np.ndarray  # nu x nu, on the input applied last
    Kw: np.ndarray  # nu x nx, on the affine term w
    Kr: np.ndarray  # nu x ny, on a constant reference
    Kref: np.ndarray  # nu x nu, on the reference input


def MpcFeedback(mpc) -> MpcGains:
    """The unconstrained first-move law of a LinearMpc with a model (SetModel, or a controller's MpcAt(context))."""
    nu, Nc, N = mpc.nu, mpc.Nc, mpc.N
    c = mpc.CondensedMatrices()
    S0 = np.linalg.inv(c["H"])[:nu]  # first move's rows of H^-1
    G = c["GamTQ"]
    E0 = np.zeros((Nc * nu, nu))
    E0[:nu] = np.eye(nu)
    tile_y = np.tile(np.eye(mpc.ny), (N, 1))
    tile_u = np.tile(np.eye(nu), (Nc, 1))
    return MpcGains(Kx=-S0 @ G @ c["Phi"], Ku=S0 @ c["DdTR"] @ E0, Kw=-S0 @ G @ c["W"],
                    Kr=S0 @ G @ tile_y, Kref=S0 @ c["Rubar"] @ tile_u)


def _closed(A, B, Kx, Ku, Ke, L, n_e):
    nx, nu = B.shape
    top = np.hstack([A + B @ Kx, B @ Ku, B @ Ke])
    mid = np.hstack([Kx, Ku, Ke])
    bot = np.hstack([np.zeros((n_e, nx + nu)), (1.0 - L) * np.eye(n_e)])
    return np.vstack([top, mid, bot])


def LegClosedLoop(gains: MpcGains, A, B, Bw, Psi, observer_gain: float) -> np.ndarray:
    """The leg MPC's closed loop on the model (A, B): the law uses w = Bw w_hat and
    u_ref = -Psi^+ w_hat with w_hat = w_true - e, so dU/de = -Kw Bw + Kref Psi^+."""
    Ke = -gains.Kw @ Bw + gains.Kref @ np.linalg.pinv(Psi)
    return _closed(A, B, gains.Kx, gains.Ku, Ke, observer_gain, Bw.shape[1])


def ArmClosedLoop(gains: MpcGains, A, B, Bw, observer_gain: float) -> np.ndarray:
    """The arm MPC's closed loop on its model: w = Bw a_hat, so dU/de = -Kw Bw."""
    return _closed(A, B, gains.Kx, gains.Ku, -gains.Kw @ Bw, observer_gain, Bw.shape[1])


def ClosedLoopStateNames(model_names, nu: int, n_e: int) -> list:
    return list(model_names) + [f"u_prev_{i}" for i in range(nu)] + [f"observer_error_{i}" for i in range(n_e)]
