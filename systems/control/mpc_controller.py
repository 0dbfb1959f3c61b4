"""MpcController: what the leg and arm MPC LeafSystems share.

Everything that changes during a run is Context state, so a cloned Context continues on its own
and `Simulator.Initialize` starts the controller afresh:
- discrete state: one vector of named slices (held outputs, the estimator, the last measurement,
  references); outputs read slices of it, so they are held between ticks (a zero-order hold);
- abstract state: an `MpcMemory`, the model in use (an immutable `MpcModel`: the condensed
  prediction, the affine input matrix, where it was linearized) and the last plan (warm start and
  fallback). It is replaced, never mutated, so Contexts may share it.
Each tick at t = k T runs in two phases, so that the new outputs reach the plant one plant step
after the measurement (a computation delay of one step, as a discrete controller beside a
discrete plant has): a periodic unrestricted update computes the tick from the state at t and
stores it, the new discrete state included, in the MpcMemory (`pending`); a periodic discrete
update at the same t latches `pending` into the discrete state, simultaneously with the plant's
own step at t, which still sees the previous outputs. An initialization event resets both. The
LinearMpc the controller owns holds only constants (weights, bounds) and a scratch program.
"""

import dataclasses

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from locosoil.systems.control.condensed_model import CondensedModel
from locosoil.systems.control.linear_mpc import LinearMpc


@dataclasses.dataclass(frozen=True, eq=False)
class MpcModel:
    """One linearization of a controller's model; immutable (a deep copy is itself)."""

    condensed: CondensedModel  # the prediction and cost matrices of (A, B, C, D)
    Bw: np.ndarray  # the affine input matrix: x+ = A x + B u + Bw a
    point: np.ndarray  # where it was linearized (the re-linearization rule's reference)
    terms: tuple = ()  # controller-specific terms (the leg MPC's Psi, soil K_i, soil B_i)

    def __post_init__(self):
        for a in (self.Bw, self.point):
            a.setflags(write=False)

    def __deepcopy__(self, memo):
        return self


@dataclasses.dataclass(frozen=True, eq=False)
class MpcMemory:
    """The abstract state of an MpcController: the model in use and the last plan (None before
    the first tick)."""

    model: MpcModel = None
    plan: np.ndarray = None  # Nc x nu
    pending: np.ndarray = None  # the discrete state this tick computed, latched at the same time

    def __deepcopy__(self, memo):
        return self


class MpcController(LeafSystem):
    def __init__(self):
        super().__init__()
        self._mpc = None
        self._failure_window = None

    def SetFailureWindow(self, window):
        """Fault injection, set before simulating: every solve with t0 <= t < t1 fails as a
        solver failure would (the shifted previous plan is used and the status says so); None
        clears it."""
        self._failure_window = None if window is None else (float(window[0]), float(window[1]))

    def _Failing(self, context) -> bool:
        w = self._failure_window
        return w is not None and w[0] <= context.get_time() < w[1]

    def _DeclarePackedState(self, sizes: dict, period: float):
        """Declares the discrete state as named slices of one vector, the MpcMemory abstract
        state, the periodic update (calls `_Tick`) and the initialization reset."""
        self._slices, o = {}, 0
        for key, n in sizes.items():
            self._slices[key] = slice(o, o + n)
            o += n
        self._xd = self.DeclareDiscreteState(o)
        self._memory = self.DeclareAbstractState(AbstractValue.Make(MpcMemory()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._OnTick)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._OnLatch)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._OnInitialize)

    def _OnTick(self, context, state):
        xd, memory = self._Tick(context)
        xd = np.array(xd, float)
        xd.setflags(write=False)
        state.get_mutable_abstract_state(self._memory).set_value(dataclasses.replace(memory, pending=xd))

    def _OnLatch(self, context, discrete_state):
        pending = self.memory(context).pending
        if pending is not None:
            discrete_state.get_mutable_vector(self._xd).SetFromVector(pending)

    def _OnInitialize(self, context, state):
        state.get_mutable_discrete_state(self._xd).SetFromVector(np.zeros(self._slices_size()))
        state.get_mutable_abstract_state(self._memory).set_value(MpcMemory())

    def _Tick(self, context):
        """(new discrete state vector, new MpcMemory) of one controller tick."""
        raise NotImplementedError

    def _slices_size(self) -> int:
        return max(sl.stop for sl in self._slices.values())

    def _DeclareHeldOutput(self, name: str, key: str):
        """An output port that reads the slice `key` of the discrete state."""
        sl = self._slices[key]

        def calc(context, output):
            output.SetFromVector(context.get_discrete_state(self._xd).CopyToVector()[sl])

        return self.DeclareVectorOutputPort(name, sl.stop - sl.start, calc, {self.xd_ticket()})

    @property
    def mpc(self) -> LinearMpc:
        """The LinearMpc this controller solves (weights and bounds; no model of its own)."""
        return self._mpc

    @property
    def state_slices(self) -> dict:
        """The discrete state's named slices."""
        return dict(self._slices)

    def memory(self, context) -> MpcMemory:
        """The MpcMemory in this controller's Context."""
        return context.get_abstract_state(self._memory).get_value()

    def MpcAt(self, context) -> LinearMpc:
        """The controller's LinearMpc at the model of `context` (a copy; see LinearMpc.WithModel)."""
        model = self.memory(context).model
        if model is None:
            raise RuntimeError(f"{self.get_name()}: no model yet (simulate at least one tick)")
        return self._mpc.WithModel(model.condensed)

    def linearization(self, context):
        """(A, B, C, D) of the discrete model in use in `context`, and the affine input matrix B_w."""
        model = self.memory(context).model
        if model is None:
            raise RuntimeError(f"{self.get_name()}: no model yet (simulate at least one tick)")
        c = model.condensed
        return c.A, c.B, c.C, c.D, model.Bw

    def packed_state(self, context) -> dict:
        """The controller's discrete state by name (copies)."""
        x = context.get_discrete_state(self._xd).CopyToVector()
        return {k: np.array(x[sl]) for k, sl in self._slices.items()}

    def SetPackedState(self, context, values: dict):
        """Overwrites the named slices in `values` of the controller's discrete state."""
        x = context.get_discrete_state(self._xd).CopyToVector()
        for k, v in values.items():
            x[self._slices[k]] = v
        context.SetDiscreteState(self._xd, x)
