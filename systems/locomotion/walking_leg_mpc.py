"""WalkingLegMpc: the leg-force MPC with the contact schedule in its horizon, tracking a commanded
velocity (forward, lateral, yaw rate).

On top of LegForceMpc (same model, observer, constraints, torques by eq. 12):
- the stance set comes from the `contact` input (the swing controller's touchdown detection):
  the trunk's response Psi is that of the feet the soil holds now, and the model is re-linearized
  whenever a foot lifts off or touches down;
- a foot in swing now that the schedule puts in stance later in the horizon has, in the
  prediction model, its columns of Psi under the contact set of its first planned stance move
  (`_ModelResponse`; `next_stance`, on but for the pace: walk_gains.GAIT_LEG_MPC). With them
  zero, as a swing foot's response is now, the MPC predicted a flight where the next pair lands,
  and pushed the current pair to its force bound ahead of it: the Go2 + Z1's trot at 0.22 m/s
  hopped 39 mm with 40-50 ms of flight a step (height rms 16.4 mm; 2.2 mm with them);
- per move k of the horizon, a foot planned in swing at t + (k + 1/2) T carries no force (its
  input bounds are zero); move 0 uses the measured stance;
- the trunk's reference moves with the command: p_ref and the heading advance every tick by the
  commanded velocity (ramped in over `accel_time` after the gait starts, out over it after
  `stop_time`), at the height and with the roll and pitch of the first tick; the output
  reference over the horizon previews it. On a ground map (`terrain`: the shape the robot sees,
  systems/sensing/terrain_view.py) the height, roll and pitch follow the ground plane under the
  feet's nominal points (the hips' projections) as the reference moves: each tick adds their
  change, so the first tick's offsets from the ground are kept; the horizon previews the rise.

With the optional input `gait_clock` (a StepTrigger's [start_time, stop_time], push recovery) the
schedule's clock is the Context's, and while the steps last (start <= t < stop + one period) the
reference's horizontal position is the trunk's own (no pull back to where it was pushed from:
the MPC only brakes, through its velocity term, while the steps land at the capture point); from
then on it holds where the steps left it. (A reference at the capture point p_xy + v_xy / omega,
updated every tick, runs away: it leads the trunk by v / omega and the MPC chases it.)

Ports: as LegForceMpc, plus inputs `contact` (4, 1 = stance, LEG_NAMES order) and `gait_clock`
(optional, 2).
"""

import dataclasses
import math

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RotationMatrix, RollPitchYaw

from locosoil.systems.locomotion.gait_schedule import GaitSchedule
from locosoil.systems.control.leg_force_mpc import LegForceMpc
from locosoil.systems.control.leg_model import N_FEET, NX
from locosoil.systems.locomotion.step_trigger import clocked_schedule, recovering
from locosoil.systems.multibody.serial_leg import NominalFeet
from locosoil.systems.sensing.terrain_view import support_plane


@dataclasses.dataclass
class CommandSegment:
    """One stretch of a route: a body-frame velocity held from `start_time` to `stop_time`, ramped
    in and out over the route's `accel_time` (its area, in s at the full command, is
    stop_time - start_time when that is at least accel_time)."""

    speed: float = 0.0  # m/s, forward
    lateral: float = 0.0  # m/s, to the left
    yaw_rate: float = 0.0  # rad/s
    start_time: float = 0.0  # s
    stop_time: float = 0.0  # s


@dataclasses.dataclass
class WalkCommand:
    """The commanded trunk velocity, in the heading frame (x forward), and its ramps. With
    `segments` (a route: turn, then walk, ...) the command is their sum and the fields speed,
    lateral, yaw_rate are unused; stop_time is then the last segment's."""

    speed: float = 0.5  # m/s, forward
    lateral: float = 0.0  # m/s, to the left
    yaw_rate: float = 0.0  # rad/s
    accel_time: float = 1.0  # s, the ramp from standing to the command after the gait starts
    stop_time: float = math.inf  # s, the ramp back to zero starts here
    segments: list = dataclasses.field(default_factory=list)  # CommandSegment, in time order


def _trapezoid(t0: float, t1: float, accel_time: float, t: float) -> float:
    """0..1: up over accel_time from t0, down over it from t1."""
    if accel_time <= 0:
        return float(t0 <= t < t1)
    up = min(max((t - t0) / accel_time, 0.0), 1.0)
    return min(up, 1.0 - min(max((t - t1) / accel_time, 0.0), 1.0))


def command_scale(command: WalkCommand, start: float, t: float) -> float:
    """0..1: the ramp of the command at time t (0 before the gait's start); for a route, the
    largest of its segments' ramps."""
    if command.segments:
        return max(_trapezoid(g.start_time, g.stop_time, command.accel_time, t) for g in command.segments)
    return _trapezoid(start, command.stop_time, command.accel_time, t)


def body_velocity(command: WalkCommand, start: float, t: float) -> np.ndarray:
    """[v_x, v_y (m/s), yaw rate (rad/s)] commanded at t in the heading frame."""
    if command.segments:
        return sum(_trapezoid(g.start_time, g.stop_time, command.accel_time, t)
                   * np.array([g.speed, g.lateral, g.yaw_rate]) for g in command.segments)
    return command_scale(command, start, t) * np.array([command.speed, command.lateral, command.yaw_rate])


def _body_velocity_floats(command: WalkCommand, start: float, t: float) -> tuple:
    """body_velocity's three values as floats (the same arithmetic, in the same order)."""
    if command.segments:
        vx = vy = wz = 0.0
        for g in command.segments:
            k = _trapezoid(g.start_time, g.stop_time, command.accel_time, t)
            vx, vy, wz = vx + k * g.speed, vy + k * g.lateral, wz + k * g.yaw_rate
        return vx, vy, wz
    k = command_scale(command, start, t)
    return k * command.speed, k * command.lateral, k * command.yaw_rate


def commanded_velocity(command: WalkCommand, start: float, t: float, yaw: float):
    """(v_W (2), yaw rate) commanded at t with the heading `yaw` (rad)."""
    vx, vy, wz = _body_velocity_floats(command, start, t)
    c, n = math.cos(yaw), math.sin(yaw)
    return np.array([c * vx - n * vy, n * vx + c * vy]), wz


def commanded_velocities(command: WalkCommand, start: float, times, yaw: float):
    """commanded_velocity at each of `times` with one heading: (v_W (n x 2), yaw rates (n))."""
    c, n = math.cos(yaw), math.sin(yaw)
    v, wz = np.empty((len(times), 2)), np.empty(len(times))
    for i, t in enumerate(times):
        vx, vy, wz[i] = _body_velocity_floats(command, start, t)
        v[i, 0], v[i, 1] = c * vx - n * vy, n * vx + c * vy
    return v, wz


def reference_path(command: WalkCommand, start: float, period: float, t_end: float, yaw0: float = 0.0):
    """(times, [x, y, yaw] per tick): the trunk reference WalkingLegMpc integrates from (0, 0,
    yaw0), tick by tick at `period` (s), as it does (the heading of each tick's start)."""
    n = int(math.floor(t_end / period + 1e-9)) + 1
    out = np.zeros((n, 3))
    out[0, 2] = yaw0
    for k in range(1, n):
        t = (k - 1) * period
        v, wz = commanded_velocity(command, start, t, out[k - 1, 2]) if t >= start - 1e-12 else (np.zeros(2), 0.0)
        out[k, 0:2] = out[k - 1, 0:2] + v * period
        out[k, 2] = out[k - 1, 2] + wz * period
    return np.arange(n) * period, out


class WalkingLegMpc(LegForceMpc):
    """Args: as LegForceMpc, plus the GaitSchedule and the WalkCommand; `next_stance` False keeps a
    swing foot's columns of Psi zero over the whole horizon (walk_gains.GaitModelsNextStance)."""

    def __init__(self, plant, params, soil, reference_depth: float, schedule: GaitSchedule, command: WalkCommand,
                 terrain=None, foot_radii=None, next_stance: bool = True):
        super().__init__(plant, params, soil, reference_depth, terrain, foot_radii)
        self._schedule, self._command = schedule, command
        self._next_stance = bool(next_stance)
        self._hips = list(NominalFeet(plant))  # m, the feet's nominal points (the paper robot's hips)
        self._contact_port = self.DeclareVectorInputPort("contact", N_FEET)
        self._clock = self.DeclareVectorInputPort("gait_clock", 2)
        self._lo = np.tile(self._mpc.u_min, (self._mpc.Nc, 1))
        self._hi = np.tile(self._mpc.u_max, (self._mpc.Nc, 1))

    def _Stance(self, context) -> np.ndarray:
        return self._contact_port.Eval(context) > 0.5

    def _ModelResponse(self, context, osf, tasks, stance, Psi):
        if stance.all() or not self._next_stance:
            return Psi
        t, T = context.get_time(), self._T
        plan = clocked_schedule(self._schedule, self._clock, context).contact_plan(t + 0.5 * T, T, self._mpc.N)
        out, by_set = Psi.copy(), {}
        for i in np.flatnonzero(~stance):
            later = np.flatnonzero(plan[1:, i])  # move 0 is the measured stance
            if later.size == 0:
                continue  # in swing over the whole horizon: no force, no column
            held = plan[later[0] + 1].copy()
            key = tuple(held)
            if key not in by_set:
                by_set[key] = self.TrunkResponse(osf, tasks, held)[0]
            out[:, 3 * i:3 * i + 3] = by_set[key][:, 3 * i:3 * i + 3]
        return out

    def _MoveBounds(self, context, stance):
        t, T = context.get_time(), self._T
        lo, hi = self._lo.copy(), self._hi.copy()
        plan = clocked_schedule(self._schedule, self._clock, context).contact_plan(t + 0.5 * T, T, self._mpc.Nc)  # each move at its middle
        plan[0] = stance  # move 0: what the feet are doing now
        for k, planned in enumerate(plan):
            for i in range(N_FEET):
                if not planned[i]:
                    lo[k, 3 * i:3 * i + 3] = hi[k, 3 * i:3 * i + 3] = 0.0
        return lo, hi

    def _Reference(self, context, xd, started):
        S, T, t = self._slices, self._T, context.get_time()
        q = xd[S["q_ref"]] / np.linalg.norm(xd[S["q_ref"]])
        rpy = RollPitchYaw(RotationMatrix(Quaternion(q)))
        yaw = rpy.yaw_angle()
        start = clocked_schedule(self._schedule, self._clock, context).params.start_time
        plane = None  # the ground plane under the feet at the reference (a map's), once per tick
        if started and recovering(self._schedule, self._clock, context):  # stepping on a push: no pull back, only braking
            xd[S["p_ref"]][0:2] = self._state_port.Eval(context)[4:6]
        elif started:  # advance the reference by the command over the tick
            v, wz = commanded_velocity(self._command, start, t, yaw)
            p0 = xd[S["p_ref"]][0:2].copy()
            xd[S["p_ref"]][0:2] += v * T
            roll, pitch = rpy.roll_angle(), rpy.pitch_angle()
            if self._terrain is not None:  # follow the ground plane under the feet
                z0, r0, q0 = support_plane(self._terrain, p0[0], p0[1], yaw, self._hips)
                z1, r1, q1 = plane = support_plane(self._terrain, *xd[S["p_ref"]][0:2], yaw + wz * T, self._hips)
                xd[S["p_ref"]][2] += z1 - z0
                roll, pitch = roll + r1 - r0, pitch + q1 - q0
            yaw += wz * T
            xd[S["q_ref"]] = RotationMatrix(RollPitchYaw(roll, pitch, yaw)).ToQuaternion().wxyz()
        p_ref = xd[S["p_ref"]]
        R_ref = RotationMatrix(Quaternion(xd[S["q_ref"]]))
        r = np.zeros((self._mpc.N, NX))
        rise = np.zeros(2)  # dz/dx, dz/dy (world) of the ground plane under the feet
        if self._terrain is not None and started:
            _, gr, gp = plane if plane is not None else support_plane(self._terrain, p_ref[0], p_ref[1], yaw, self._hips)
            a, b, c, s = -math.tan(gp), math.tan(gr), math.cos(yaw), math.sin(yaw)
            rise = np.array([a * c - b * s, a * s + b * c])
        moves = np.arange(1, self._mpc.N + 1)  # each move's end is moves T from now
        v, wz = commanded_velocities(self._command, start, [t + k * T for k in range(1, self._mpc.N + 1)], yaw)
        r[:, 0:2] = v * moves[:, None] * T
        r[:, 2] = rise[0] * r[:, 0] + rise[1] * r[:, 1]
        r[:, 5] = wz * moves * T
        r[:, 8] = wz
        r[:, 9:11] = v
        r[:, 11] = rise[0] * v[:, 0] + rise[1] * v[:, 1]
        return p_ref, R_ref, r

