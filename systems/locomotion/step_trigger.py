"""StepTrigger: when standing alone cannot hold a push, start stepping (push recovery).

Every `period` it reads the trunk's state and takes the capture point of the linear inverted
pendulum, xi = p_xy + v_xy / omega, omega = sqrt(g / h): the point the trunk would come to rest
over were a foot put there now. Its offset from the trunk, |v_xy| / omega (m), decides:
- standing, offset > `trigger_distance`: the gait's clock starts now (start = t, stop = inf):
  the gait (a trot by default) steps in place, the swing feet land by Raibert's rule with its
  capture-point term (`raibert_foothold`), so each step goes where the trunk is heading, and the
  leg MPC's reference is the trunk's own position while the steps last (WalkingLegMpc: it brakes
  rather than dragging the trunk back to where it was pushed from);
- stepping for at least `min_cycles` periods and the offset under `settle_distance` (or
  `max_cycles` periods stepped): stop = t: a foot in swing finishes its step, then all stand;
- one gait period after the stop it is armed again (a second push steps again).

Ports: input `state` ([q; v]); output `gait_clock` (2: [start_time, stop_time] (s) of the gait's
clock, start = inf before the first trigger), read by the swing controller and the leg MPC in
place of their GaitParams' times. State (discrete): [stepping (0/1), start_time, stop_time].
"""

import dataclasses
import math

import numpy as np
from pydrake.systems.framework import LeafSystem


@dataclasses.dataclass
class StepTriggerParams:
    """When to step and when to stop; the same on every soil."""

    period: float = 0.002  # s, the update (the swing controller's)
    trigger_distance: float = 0.03  # m, the capture point's offset that starts the steps (a 0.11 m/s
    # trunk velocity, ~8 N s on the 75 kg robot: the stance controller alone holds up to 25 N s
    # backwards, so stepping starts well inside what it could hold)
    settle_distance: float = 0.01  # m, under it (after min_cycles) the steps stop
    min_cycles: int = 2  # gait periods stepped at least
    max_cycles: int = 8  # gait periods stepped at most
    trunk_height: float = 0.735  # m, h of omega = sqrt(g / h)
    gravity: float = 9.81  # m/s^2


def capture_offset(v_xy, trunk_height: float, gravity: float = 9.81) -> np.ndarray:
    """xi - p (m, 2): the capture point's offset from the trunk, v_xy / omega."""
    return np.asarray(v_xy, float)[:2] / math.sqrt(gravity / trunk_height)


def clocked_schedule(schedule, clock_port, context):
    """`schedule` (a GaitSchedule) with the clock of `clock_port` (a `gait_clock` input) where it
    is connected, else itself."""
    if not clock_port.HasValue(context):
        return schedule
    start, stop = clock_port.Eval(context)
    return schedule.with_clock(start, stop)


def recovering(schedule, clock_port, context) -> bool:
    """Stepping on a push: from the clock's start to one gait period after its stop (the
    trigger's `stepping` span)."""
    if not clock_port.HasValue(context):
        return False
    start, stop = clock_port.Eval(context)
    return start <= context.get_time() < stop + schedule.period


class StepTrigger(LeafSystem):
    """Args: nq, nv (the plant's), gait period (s), params (StepTriggerParams)."""

    def __init__(self, nq: int, nv: int, gait_period: float, params: StepTriggerParams = None):
        super().__init__()
        self._p = params or StepTriggerParams()
        self._gait_period = float(gait_period)
        self._nq = nq
        self._state = self.DeclareVectorInputPort("state", nq + nv)
        self._clock = self.DeclareDiscreteState(np.array([0.0, math.inf, math.inf]))
        self.DeclarePeriodicDiscreteUpdateEvent(self._p.period, 0.0, self._Update)
        self.DeclareVectorOutputPort("gait_clock", 2, self._Output, {self.xd_ticket()})

    def _Output(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._clock).value()[1:3])

    def _Update(self, context, discrete_state):
        p = self._p
        x = self._state.Eval(context)
        offset = float(np.linalg.norm(capture_offset(x[self._nq + 3:self._nq + 5], p.trunk_height, p.gravity)))
        clock = next_clock(context.get_discrete_state(self._clock).value(), context.get_time(), offset,
                           self._gait_period, p)
        discrete_state.get_mutable_vector(self._clock).SetFromVector(clock)


def next_clock(clock, t: float, offset: float, gait_period: float, p: StepTriggerParams) -> np.ndarray:
    """The trigger's rule: [stepping, start, stop] after an update at t (s) with the capture
    point `offset` (m) from the trunk."""
    stepping, start, stop = clock
    if stepping == 0.0:
        if offset > p.trigger_distance:
            stepping, start, stop = 1.0, t, math.inf
    elif math.isinf(stop):
        stepped = (t - start) / gait_period
        if (stepped >= p.min_cycles and offset < p.settle_distance) or stepped >= p.max_cycles:
            stop = t
    elif t >= stop + gait_period:
        stepping = 0.0  # every swing begun before the stop has landed: armed again
    return np.array([stepping, start, stop])
