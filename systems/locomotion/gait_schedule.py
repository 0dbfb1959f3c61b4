"""Gait schedules, swing-foot trajectories and footholds: the pure models of walking.

Gaits (phase offsets are fractions of the period; a leg is in stance while its phase is below
the duty factor):

| gait  | period (s) | duty | front_left | front_right | rear_left | rear_right | pattern |
|-------|-----------:|-----:|-----------:|------------:|----------:|-----------:|---------|
| trot  | 0.40 | 0.50 | 0.00 | 0.50 | 0.50 | 0.00 | diagonal pairs |
| pace  | 0.40 | 0.50 | 0.00 | 0.50 | 0.00 | 0.50 | lateral pairs |
| walk  | 0.80 | 0.75 | 0.50 | 0.00 | 0.75 | 0.25 | one foot at a time, lateral sequence (RL, FL, RR, FR): 3 down |
| stand |   -  | 1.00 | 0.00 | 0.00 | 0.00 | 0.00 | all four |

The pace's stance feet land at half the hips' width (STANCE_WIDTH, below).

Transitions are part of the schedule: every foot is in stance before `start_time`; the gait's
clock starts there (each foot first lifts at its own offset); after `stop_time` a foot that is in
swing finishes its step and every foot then stays in stance. The two times may come from the
Context instead (`with_clock`: a StepTrigger starts and stops the clock on a push).

A swing runs from lift-off to touchdown: horizontally a minimum-jerk path from the lift-off point
to the planned foothold, vertically the same path plus a bump of height `swing_height` (zero
velocity and acceleration at both ends), ending `touchdown_depth` below the surface (the expected
sinkage). Footholds follow Raibert's rule with capture-point feedback:
    p_td = p_hip(t_td) + (T_stance / 2) v_cmd + sqrt(h / g) (v - v_cmd),
clipped to a disc of `max_step` around the hip's projection.
"""

import dataclasses
import math

import numpy as np

from locosoil.models.robots.robot import LEG_NAMES
from locosoil.systems.locomotion.swing_kernel import raibert_xy, step_over_point, swing_point, swing_windows

GAIT_TABLE = {
    "trot": (0.40, 0.50, {"front_left": 0.0, "front_right": 0.5, "rear_left": 0.5, "rear_right": 0.0}),
    "pace": (0.40, 0.50, {"front_left": 0.0, "front_right": 0.5, "rear_left": 0.0, "rear_right": 0.5}),
    "walk": (0.80, 0.75, {"front_left": 0.5, "front_right": 0.0, "rear_left": 0.75, "rear_right": 0.25}),
    "stand": (1.00, 1.00, {leg: 0.0 for leg in LEG_NAMES}),
}
GAITS = tuple(GAIT_TABLE)
# The stance feet's lateral offsets from the trunk's centre line, as a share of the nominal
# stance's (the hips'), per gait; 1 where a gait is not named. A pace holds its roll on one side's
# pair, whose ground force must pass near the centre of mass: with the feet under the hips (0.30 m
# out at 0.735 m) that takes |f_y| / f_z ~ 0.41, more than dry sand (0.35 at its shear modulus) or
# clayey soil (0.27-0.31) gives, and the pace fell on both; at half the width it takes ~0.2.
STANCE_WIDTH = {"pace": 0.5}


@dataclasses.dataclass
class GaitParams:
    """One gait with its timing; None fields take the gait's row of GAIT_TABLE."""

    gait: str = "trot"  # trot, pace, walk or stand
    period: float = None  # s; None: the table's
    duty: float = None  # stance fraction of the period; None: the table's
    start_time: float = 0.5  # s of standing before the gait's clock starts
    stop_time: float = math.inf  # s; after it each foot finishes its step and stays down
    swing_height: float = 0.08  # m, the bump above the lift-off-to-touchdown line
    touchdown_depth: float = 0.0  # m, planned touchdown below the surface (expected sinkage)
    max_step: float = 0.25  # m, footholds within this of the hip's ground projection
    stance_width: float = None  # share of the nominal stance's lateral offsets; None: STANCE_WIDTH's


class GaitSchedule:
    """The contact schedule of a GaitParams: stance or swing per foot at any time."""

    def __init__(self, params: GaitParams):
        if params.gait not in GAIT_TABLE:
            raise ValueError(f"gait = {params.gait!r} is unknown: allowed {', '.join(GAITS)}")
        period, duty, offsets = GAIT_TABLE[params.gait]
        self.params = params
        self.period = float(params.period or period)
        self.duty = float(params.duty if params.duty is not None else duty)
        self.offsets = dict(offsets)
        self._offsets = np.array([self.offsets[leg] for leg in LEG_NAMES])
        if not (0.0 < self.duty <= 1.0 and self.period > 0.0):
            raise ValueError(f"duty = {self.duty!r}, period = {self.period!r}: allowed 0 < duty <= 1, period > 0")
        width = params.stance_width if params.stance_width is not None else STANCE_WIDTH.get(params.gait, 1.0)
        if not 0.0 < width <= 1.5:
            raise ValueError(f"stance_width = {width!r}: allowed 0 < stance_width <= 1.5")
        self.stance_width = float(width)

    def with_clock(self, start_time: float, stop_time: float) -> "GaitSchedule":
        """The same gait with its clock started and stopped at other times (a StepTrigger's
        `gait_clock`); self when they are this schedule's."""
        p = self.params
        if start_time == p.start_time and stop_time == p.stop_time:
            return self
        return GaitSchedule(dataclasses.replace(p, period=self.period, duty=self.duty, start_time=float(start_time),
                                                stop_time=float(stop_time)))

    def _cycle(self, leg: str, t: float):
        """(cycle index, phase in [0, 1)) of `leg` at t: u = (t - start) / period + offset."""
        u = (t - self.params.start_time) / self.period + self.offsets[leg]
        k = math.floor(u)
        return k, u - k

    def swing_window(self, leg: str, t: float):
        """(t_liftoff, t_touchdown) of the swing `leg` is in at t, or None when it is in stance.
        The window is computed from the cycle index, so it is the same, to the last bit, for
        every t inside it (a controller may compare it for equality)."""
        p = self.params
        if self.duty >= 1.0 or t < p.start_time:
            return None
        k, phase = self._cycle(leg, t)
        if phase < self.duty:
            return None
        t_lift = p.start_time + (k + self.duty - self.offsets[leg]) * self.period
        if t_lift < p.start_time - 1e-12 or t_lift >= p.stop_time:
            return None  # the gait had not started at that lift-off, or it had stopped
        return t_lift, p.start_time + (k + 1 - self.offsets[leg]) * self.period

    def swing_windows(self, t: float, out: np.ndarray) -> np.ndarray:
        """swing_window of every leg (LEG_NAMES order) into `out` (4 x 2; NaN: in stance), compiled
        (swing_kernel.swing_windows: the same bits)."""
        p = self.params
        swing_windows(float(t), float(p.start_time), float(p.stop_time), self.period, self.duty, self._offsets, out)
        return out

    def in_stance(self, leg: str, t: float) -> bool:
        return self.swing_window(leg, t) is None

    def contact(self, t: float) -> np.ndarray:
        """Stance flags (4, LEG_NAMES order) at t."""
        return np.array([self.in_stance(leg, t) for leg in LEG_NAMES])

    def contact_plan(self, t: float, dt: float, steps: int) -> np.ndarray:
        """Planned stance (steps x 4) sampled at t, t + dt, ..., t + (steps-1) dt. An MPC whose
        move k acts over [t_k, t_k + dt) passes t = t_0 + dt/2: each move sees the schedule at its
        middle (a foot in swing there carries no force in that move). `in_stance` at each sample,
        the same arithmetic on arrays."""
        p = self.params
        times = t + np.arange(steps) * dt
        if self.duty >= 1.0:
            return np.ones((steps, len(LEG_NAMES)), bool)
        offsets = np.array([self.offsets[leg] for leg in LEG_NAMES])
        u = (times[:, None] - p.start_time) / self.period + offsets
        k = np.floor(u)
        t_lift = p.start_time + (k + self.duty - offsets) * self.period
        swing = ((times[:, None] >= p.start_time) & (u - k >= self.duty) & (t_lift >= p.start_time - 1e-12)
                 & (t_lift < p.stop_time))
        return ~swing

    def stance_duration(self) -> float:
        return self.duty * self.period


@dataclasses.dataclass(frozen=True)
class SwingTrajectory:
    """p_WF(t) from p0 (lift-off, m, world) at t0 to p1 (touchdown) at t1, with a bump of `height`
    (swing_kernel.swing_point)."""

    p0: tuple
    p1: tuple
    t0: float
    t1: float
    height: float

    def at(self, t: float):
        """(p, v, a): the foot's planned position (m), velocity (m/s), acceleration (m/s^2)."""
        out = np.empty((3, 3))
        swing_point(np.asarray(self.p0, float), np.asarray(self.p1, float), float(self.t0), float(self.t1),
                    float(self.height), float(t), out)
        return out[0], out[1], out[2]


def raibert_foothold(p_hip_td, v_trunk, v_cmd, stance_duration: float, trunk_height: float,
                     max_step: float, gravity: float = 9.81) -> np.ndarray:
    """The touchdown point (x, y) on the ground: under the hip at touchdown, half a stance of the
    commanded velocity ahead, plus the capture-point feedback sqrt(h / g) (v - v_cmd), clipped
    to `max_step` (m) around the hip's projection (swing_kernel.raibert_xy)."""
    return np.array(raibert_xy(float(p_hip_td[0]), float(p_hip_td[1]), float(v_trunk[0]), float(v_trunk[1]),
                               float(v_cmd[0]), float(v_cmd[1]), float(stance_duration), float(trunk_height),
                               float(max_step), float(gravity)))


@dataclasses.dataclass(frozen=True)
class StepOverTrajectory:
    """A swing over an edge: up to `apex` (m, world z) over the first 35 % of the swing, across
    from 20 % to 80 %, down to p1 over the last 35 %, each stretch a minimum-jerk blend (so the
    foot rises before it moves toward a riser and is over the foothold before it descends; the
    bump of SwingTrajectory rises only 26 % of its height by a fifth of the swing)."""

    p0: tuple
    p1: tuple
    t0: float
    t1: float
    apex: float

    def at(self, t: float):
        """(p, v, a), as SwingTrajectory.at (swing_kernel.step_over_point)."""
        out = np.empty((3, 3))
        step_over_point(np.asarray(self.p0, float), np.asarray(self.p1, float), float(self.t0), float(self.t1),
                        float(self.apex), float(t), out)
        return out[0], out[1], out[2]
