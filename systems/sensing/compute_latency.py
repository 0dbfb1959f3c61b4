"""ComputeLatency: an MPC's output reaches the robot only after the MPC has computed it, as on a
robot whose MPC solves in its own thread while the fast loops (swing legs, impedance, whole-body
command) run on.

Every plant step h it pushes the MPC's command into a ring of the last n + 1 commands (discrete
state; `max_steps` + 1 when measured) and outputs the one from n steps ago:
- fixed latency L (s): n = ceil(L / h - 1e-9), the same every step (deterministic);
- measured: n = ceil(solve / h) for the MPC's last solve time (its `status` input, [status,
  solve ms, linearizations]), capped at `max_steps`: each tick's own wall time, so a run is not
  repeatable (for studies of the real-time controller).
With L = 0 the output is the input of the same step: nothing changes.

Ports: input `command` (n, the MPC's torques, N m), `status` (3; measured only); output
`command` (n, delayed). State: the ring and its newest slot.
"""

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem


class ComputeLatency(LeafSystem):
    """Args: n (the command's size), time_step h (s), latency (s, >= 0) or "measured", max_steps
    (measured: the ring's length less one, the longest delay in plant steps)."""

    def __init__(self, n: int, time_step: float, latency, max_steps: int = 200):
        super().__init__()
        self._na, self._h = int(n), float(time_step)
        self._measured = latency == "measured"
        self._fixed = 0 if self._measured else int(math.ceil(float(latency) / self._h - 1e-9))
        self._n = (int(max_steps) if self._measured else self._fixed) + 1  # ring slots
        self._input = self.DeclareVectorInputPort("command", self._na)
        if self._measured:
            self._status = self.DeclareVectorInputPort("status", 3)
        # ring (n x na) then the index of the newest slot
        self._state = self.DeclareDiscreteState(self._n * self._na + 1)
        self.DeclarePeriodicDiscreteUpdateEvent(self._h, 0.0, self._Update)
        self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
        feedthrough = self._measured or self._fixed == 0
        self.DeclareVectorOutputPort("command", self._na, self._CalcOutput, prerequisites_of_calc={
            self.all_sources_ticket() if feedthrough else self.xd_ticket()})

    @property
    def fixed_steps(self) -> int:
        """The fixed delay in plant steps (0 when measured)."""
        return self._fixed

    def _Ring(self, context):
        x = context.get_discrete_state(self._state).get_value()
        return x[:-1].reshape(self._n, self._na), int(round(x[-1]))

    def _Steps(self, context) -> int:
        if not self._measured:
            return self._fixed
        ms = float(self._status.Eval(context)[1])
        return min(int(math.ceil(1e-3 * ms / self._h - 1e-9)), self._n - 1)

    def _Initialize(self, context, discrete_state):
        """Every slot holds the first command: before it, the actuators had been given it (no
        zero torques while the ring fills)."""
        ring = np.tile(self._input.Eval(context), (self._n, 1))
        discrete_state.get_mutable_vector(self._state).SetFromVector(np.append(ring.ravel(), 0.0))

    def _Update(self, context, discrete_state):
        ring, newest = self._Ring(context)
        ring = ring.copy()
        newest = (newest + 1) % self._n
        ring[newest] = self._input.Eval(context)
        discrete_state.get_mutable_vector(self._state).SetFromVector(np.append(ring.ravel(), newest))

    def _CalcOutput(self, context, output: BasicVector):
        steps = self._Steps(context)
        if steps == 0:
            output.SetFromVector(self._input.Eval(context))
            return
        ring, newest = self._Ring(context)
        # The slot written at the last update holds the command of one step ago.
        output.SetFromVector(ring[(newest - (steps - 1)) % self._n])
