"""ActuatorModel: what the joints' motors make of the commanded torques.

Every plant step h (the update is the plant's own rate):
- delay: the command reaches the motor `delay` s later, rounded to whole steps and at least one
  (the update latches the command of step k for step k + 1; a ring holds the rest);
- bandwidth: the motor's torque follows the delayed command through a first-order lag of
  corner `bandwidth` Hz, discretized exactly: tau_m += (1 - exp(-2 pi f h)) (tau_d - tau_m)
  (0: no lag);
- friction: the joint loses tau_f = coulomb tanh(q_dot / v_s) + viscous q_dot (v_s =
  `stribeck_speed`, a smooth sign), from the plant's true joint rates;
- the motor's torque is clipped to the effort limits (as the whole-body command's is), and the
  joint's friction acts beside it.

Ports: inputs `actuation` (na, N m, the command), `state` (the plant's [q; v]); output
`actuation` (na, N m, applied). State (discrete): [the ring of n commands, tau_m].
"""

import dataclasses
import math

import numpy as np
from pydrake.systems.framework import LeafSystem


@dataclasses.dataclass
class ActuatorParams:
    delay: float = 0.0  # s, command to motor
    bandwidth: float = 0.0  # Hz, the torque loop's first-order corner; 0: instantaneous
    coulomb: float = 0.0  # N m per joint
    viscous: float = 0.0  # N m s/rad per joint
    stribeck_speed: float = 0.01  # rad/s, the smooth sign's width


class ActuatorModel(LeafSystem):
    """Args: na (actuators, in the plant's actuation order), limits (na, N m), the plant step h
    (s), params, nq, nv; velocity_indices: each actuator's joint rate in v (na; None: the joints'
    velocity order after the floating base, 6..6 + na, the paper robot's)."""

    def __init__(self, na: int, limits, time_step: float, params: ActuatorParams, nq: int, nv: int,
                 velocity_indices=None):
        super().__init__()
        self._p, self._na, self._nq = params, na, nq
        self._vi = nq + (np.arange(6, 6 + na) if velocity_indices is None else np.asarray(velocity_indices, int))
        self._limit = np.asarray(limits, float)
        self._n = max(int(round(params.delay / time_step)) - 1, 0)  # the latch itself is one step
        self._alpha = 1.0 - math.exp(-2.0 * math.pi * params.bandwidth * time_step) if params.bandwidth > 0 else 1.0
        self._cmd = self.DeclareVectorInputPort("actuation", na)
        self._state = self.DeclareVectorInputPort("state", nq + nv)
        self._x = self.DeclareDiscreteState(na * (self._n + 1))
        self.DeclarePeriodicDiscreteUpdateEvent(time_step, 0.0, self._Update)
        self.DeclareVectorOutputPort("actuation", na, self._Output, {self.xd_ticket(), self._state.ticket()})

    def _Update(self, context, discrete_state):
        na, n = self._na, self._n
        x = context.get_discrete_state(self._x).value()
        ring, tau_m = x[:na * n].reshape(n, na), x[na * n:]
        cmd = self._cmd.Eval(context)
        if n:
            desired = ring[0]
            ring = np.vstack([ring[1:], cmd])
        else:
            desired = cmd
        tau_m = tau_m + self._alpha * (desired - tau_m)
        discrete_state.get_mutable_vector(self._x).SetFromVector(np.concatenate([ring.ravel(), tau_m]))

    def friction(self, qdot) -> np.ndarray:
        """tau_f (N m): the joints' friction at rates q_dot (rad/s)."""
        p = self._p
        qdot = np.asarray(qdot, float)
        return p.coulomb * np.tanh(qdot / p.stribeck_speed) + p.viscous * qdot

    def _Output(self, context, output):
        tau_m = context.get_discrete_state(self._x).value()[self._na * self._n:]
        qdot = self._state.Eval(context)[self._vi]
        output.SetFromVector(np.clip(tau_m, -self._limit, self._limit) - self.friction(qdot))
