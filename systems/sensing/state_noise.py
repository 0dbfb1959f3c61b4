"""StateNoise: the plant state with zero-mean Gaussian noise, as the controllers read it.

Per plant step k (t in [k h, (k + 1) h)) a fresh sample is drawn from a generator seeded by
(seed, k), so the output is a pure function of the time and the input: any evaluation order,
any number of evaluations, gives the same noise. Positions: the trunk position and the joint
angles get sigma_q (m, rad); the trunk orientation is rotated by a small rotation vector of
sigma_q per axis (the quaternion stays unit); velocities get sigma_v (m/s, rad/s).

Ports: input `state`, output `noisy_state` (same size).
"""

import numpy as np
from pydrake.systems.framework import LeafSystem


def quaternion_multiply(a, b):
    """The Hamilton product a * b of quaternions (w, x, y, z)."""
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def rotate_quaternion(q, theta):
    """q (w, x, y, z) composed with the rotation exp(theta) expressed in world: exp(theta) * q."""
    angle = float(np.linalg.norm(theta))
    if angle == 0.0:
        return np.asarray(q, float)
    d = np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * np.asarray(theta) / angle])
    return quaternion_multiply(d, q)


class StateNoise(LeafSystem):
    """Args: plant (finalized; the trunk is the floating base, q[0:7]), sigma_q, sigma_v, seed,
    the plant's step h (s)."""

    def __init__(self, plant, sigma_q: float, sigma_v: float, seed: int, time_step: float):
        super().__init__()
        self._nq, self._nv = plant.num_positions(), plant.num_velocities()
        self._sq, self._sv = float(sigma_q), float(sigma_v)
        self._seed, self._h = int(seed), float(time_step)
        n = self._nq + self._nv
        self._in = self.DeclareVectorInputPort("state", n)
        self.DeclareVectorOutputPort("noisy_state", n, self._Calc)

    def sample(self, t: float) -> tuple:
        """(position noise (nq - 1: rotation vector, p_WB, joints), velocity noise (nv)) at t."""
        k = int(np.floor(t / self._h + 1e-9))
        rng = np.random.default_rng([self._seed, k])
        return self._sq * rng.standard_normal(self._nq - 1), self._sv * rng.standard_normal(self._nv)

    def _Calc(self, context, output):
        x = self._in.Eval(context).copy()
        dq, dv = self.sample(context.get_time())
        x[0:4] = rotate_quaternion(x[0:4], dq[0:3])
        x[4:self._nq] += dq[3:]
        x[self._nq:] += dv
        output.SetFromVector(x)
