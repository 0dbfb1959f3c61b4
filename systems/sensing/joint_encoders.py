"""JointEncoders: the joints' angles and rates as a robot's encoders and motor drivers give them.

Every `period` it samples the plant state's joint angles (q[7:]) and holds
    q_m = Delta round(q / Delta) + n_q,   Delta = 2 pi / 2^bits  (bits = 0: no quantization),
the joint-side encoder's angle with n_q ~ N(0, sigma_q^2) drawn from a generator seeded by (seed,
k), and the rate a motor driver gives: the motor-side encoder's angle, seen at the joint through
the reduction (2 pi / 2^velocity_bits: a 16-bit motor encoder through a 9:1 gear is 19 bits),
differenced and low-passed at `velocity_cutoff` f_c (Hz),
    v_m <- v_m + alpha ((q_v - q_v,prev) / period - v_m),   alpha = period / (period + 1 / (2 pi f_c)).
The rates never read the plant's velocities: quantization reaches them through the difference
(a 19-bit step over 0.5 ms is 0.02 rad/s, low-passed to ~0.005 rad/s), and the filter lags them
(1 / (2 pi f_c) s). Differencing the 14-bit joint angle instead (0.77 rad/s per step) put the
realistic reach 4-9 mm off (measured). `velocity_cutoff` None: the plant's joint rates
themselves (an ideal rate sensor: the estimator's runs without encoder errors).

Ports: input `state` ([q; v] of the plant); outputs `joint_positions`, `joint_velocities`
(18 each, held), `measured_state` (the plant's [q; v] with the joints as the encoders read them,
the trunk's exact: for a run with encoders and no estimator). State (discrete): [q_m; v_m; q_v].
"""

import dataclasses
import math
from typing import Optional

import numpy as np
from pydrake.systems.framework import LeafSystem


@dataclasses.dataclass
class EncoderParams:
    bits: int = 14  # per turn; 0: no quantization (14 bits: 0.38 mrad)
    noise: float = 1e-4  # rad, 1 sigma
    velocity_bits: int = 19  # the motor-side encoder at the joint (16 bits x a 9:1 reduction)
    velocity_cutoff: Optional[float] = 100.0  # Hz, the differenced angles' low-pass; None: the true rates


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
        self._x = self.DeclareDiscreteState(3 * self._nj)  # [q_m; v_m; the motor-side angle q_v]
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._Update)
        n = self._nj
        self.DeclareVectorOutputPort("joint_positions", n,
                                     lambda c, o: o.SetFromVector(c.get_discrete_state(self._x).value()[:n]),
                                     {self.xd_ticket()})
        self.DeclareVectorOutputPort("joint_velocities", n,
                                     lambda c, o: o.SetFromVector(c.get_discrete_state(self._x).value()[n:2 * n]),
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
        held, n = context.get_discrete_state(self._x).value(), self._nj
        q_v = quantize(x[7:self._nq], p.velocity_bits)
        if p.velocity_cutoff is None:
            v = x[self._nq + 6:]
        elif context.get_time() <= 0.0:  # no earlier sample: the robot starts at rest
            v = np.zeros(n)
        else:
            alpha = self._period / (self._period + 1.0 / (2.0 * math.pi * p.velocity_cutoff))
            v = held[n:2 * n] + alpha * ((q_v - held[2 * n:]) / self._period - held[n:2 * n])
        discrete_state.get_mutable_vector(self._x).SetFromVector(np.concatenate([q, v, q_v]))

    def _Merged(self, context, output):
        x = self._state.Eval(context).copy()
        m = context.get_discrete_state(self._x).value()
        x[7:self._nq], x[self._nq + 6:] = m[:self._nj], m[self._nj:2 * self._nj]
        output.SetFromVector(x)
