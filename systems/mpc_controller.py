"""MpcController: what the leg and arm MPC LeafSystems share.

Each keeps its held outputs, its estimator and its last measurement in one discrete-state vector
of named slices, updated by one periodic event at the controller period; outputs read slices of
it (so they are held between ticks, a zero-order hold). Each exposes the LinearMpc it solves and
the linearization it uses.
"""

import numpy as np
from pydrake.systems.framework import LeafSystem


class MpcController(LeafSystem):
    def __init__(self):
        super().__init__()
        self._mpc = None
        self._A = self._B = self._Bw = None
        self._failure_window = None

    def SetFailureWindow(self, window):
        """Fault injection: every solve with t0 <= t < t1 fails as a solver failure would (the
        shifted previous plan is used and the status says so); None clears it."""
        self._failure_window = None if window is None else (float(window[0]), float(window[1]))

    def _ApplyFaults(self, context):
        w = self._failure_window
        self._mpc.force_failure = w is not None and w[0] <= context.get_time() < w[1]

    def _DeclarePackedState(self, sizes: dict, period: float, update):
        """Declares the discrete state as named slices of one vector and the periodic update."""
        self._slices, o = {}, 0
        for key, n in sizes.items():
            self._slices[key] = slice(o, o + n)
            o += n
        self._xd = self.DeclareDiscreteState(o)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, update)

    def _DeclareHeldOutput(self, name: str, key: str):
        """An output port that reads the slice `key` of the discrete state."""
        sl = self._slices[key]

        def calc(context, output):
            output.SetFromVector(context.get_discrete_state(self._xd).get_value()[sl])

        return self.DeclareVectorOutputPort(name, sl.stop - sl.start, calc, {self.xd_ticket()})

    @property
    def mpc(self):
        """The LinearMpc this controller solves."""
        return self._mpc

    def linearization(self):
        """(A, B, C, D) of the discrete model in use, and the affine input matrix B_w."""
        return self._A, self._B, self._mpc.C, self._mpc.D, self._Bw

    def packed_state(self, context) -> dict:
        """The controller's discrete state by name (copies)."""
        x = context.get_discrete_state(self._xd).get_value()
        return {k: np.array(x[sl]) for k, sl in self._slices.items()}
