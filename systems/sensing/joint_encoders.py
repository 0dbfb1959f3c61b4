"""JointEncoders: the joints' angles and rates as a robot's encoders and motor drivers give them.

Every `period` it samples the plant state's joint coordinates (q[7:], v[6:]) and holds
    q_m = Delta round(q / Delta) + n_q,   Delta = 2 pi / 2^bits  (bits = 0: no quantization),
    v_m = v + n_v                          (the driver's filtered rate estimate),
with n_q ~ N(0, sigma_q^2), n_v ~ N(0, sigma_v^2), drawn from a generator seeded by (seed, k).

Ports: input `state` ([q; v] of the plant); outputs `joint_positions`, `joint_velocities`
(18 each, held), `measured_state` (the plant's [q; v] with the joints as the encoders read them,
the trunk's exact: for a run with encoders and no estimator). State (discrete): [q_m; v_m].
"""

import dataclasses
import math

import numpy as np
from pydrake.systems.framework import LeafSystem


@dataclasses.dataclass
class EncoderParams:
    bits: int = 14  # per turn; 0: no quantization (14 bits: 0.38 mrad)
    noise: float = 1e-4  # rad, 1 sigma
    velocity_noise: float = 0.01  # rad/s, 1 sigma (a differentiated, filtered encoder)


def quantize(q, bits: int):
    """q (rad) rounded to the encoder's step 2 pi / 2^bits (unchanged for bits = 0)."""
    if bits <= 0:
        return np.asarray(q, float)
    step = 2.0 * math.pi / (1 << int(bits))
    return step * np.round(np.asarray(q, float) / step)


class JointEncoders(LeafSystem):
    """Args: nq, nv (the plant's; the floating base first: 7 and 6), params, seed, period (s: the
    plant's step, read every step)."""

    def __init__(self, nq: int, nv: int, params: EncoderParams, seed: int, period: float = 0.0005):
        super().__init__()
        self._p, self._seed, self._nq, self._period = params, int(seed), nq, float(period)
        self._nj = nq - 7
        self._state = self.DeclareVectorInputPort("state", nq + nv)
        self._x = self.DeclareDiscreteState(2 * self._nj)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._Update)
        n = self._nj
        self.DeclareVectorOutputPort("joint_positions", n,
                                     lambda c, o: o.SetFromVector(c.get_discrete_state(self._x).value()[:n]),
                                     {self.xd_ticket()})
        self.DeclareVectorOutputPort("joint_velocities", n,
                                     lambda c, o: o.SetFromVector(c.get_discrete_state(self._x).value()[n:]),
                                     {self.xd_ticket()})
        self.DeclareVectorOutputPort("measured_state", nq + nv, self._Merged, {self.xd_ticket(), self._state.ticket()})
        # Before the first update the held values are those of the default context's state.
        self.DeclareInitializationDiscreteUpdateEvent(self._Update)

    def _Update(self, context, discrete_state):
        p = self._p
        x = self._state.Eval(context)
        k = int(np.floor(context.get_time() / self._period + 1e-9))
        rng = np.random.default_rng([self._seed, 0xE4C, k])
        q = quantize(x[7:self._nq], p.bits) + p.noise * rng.standard_normal(self._nj)
        v = x[self._nq + 6:] + p.velocity_noise * rng.standard_normal(self._nj)
        discrete_state.get_mutable_vector(self._x).SetFromVector(np.concatenate([q, v]))

    def _Merged(self, context, output):
        x = self._state.Eval(context).copy()
        m = context.get_discrete_state(self._x).value()
        x[7:self._nq], x[self._nq + 6:] = m[:self._nj], m[self._nj:]
        output.SetFromVector(x)
