"""WalkingLegMpc: the leg-force MPC with the contact schedule in its horizon, tracking a commanded
velocity (forward, lateral, yaw rate).

On top of LegForceMpc (same model, observer, constraints, torques by eq. 12):
- the stance set comes from the `contact` input (the swing controller's touchdown detection):
  the trunk's response Psi is that of the feet the soil holds now, and the model is re-linearized
  whenever a foot lifts off or touches down;
- per move k of the horizon, a foot planned in swing at t + (k + 1/2) T carries no force (its
  input bounds are zero); move 0 uses the measured stance;
- the trunk's reference moves with the command: p_ref and the heading advance every tick by the
  commanded velocity (ramped in over `accel_time` after the gait starts, out over it after
  `stop_time`), at the height and with the roll and pitch of the first tick; the output
  reference over the horizon previews it.

Ports: as LegForceMpc, plus input `contact` (4, 1 = stance, LEG_NAMES order).
"""

import dataclasses
import math

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RotationMatrix, RollPitchYaw

from locosoil.systems.gait_schedule import GaitSchedule
from locosoil.systems.leg_force_mpc import N_FEET, NX, LegForceMpc


@dataclasses.dataclass
class WalkCommand:
    """The commanded trunk velocity, in the heading frame (x forward), and its ramps."""

    speed: float = 0.5  # m/s, forward
    lateral: float = 0.0  # m/s, to the left
    yaw_rate: float = 0.0  # rad/s
    accel_time: float = 1.0  # s, the ramp from standing to the command after the gait starts
    stop_time: float = math.inf  # s, the ramp back to zero starts here


def command_scale(command: WalkCommand, start: float, t: float) -> float:
    """0..1: the ramp of the command at time t (0 before the gait's start)."""
    up = min(max((t - start) / command.accel_time, 0.0), 1.0) if command.accel_time > 0 else float(t >= start)
    down = 1.0 - min(max((t - command.stop_time) / command.accel_time, 0.0), 1.0) if command.accel_time > 0 \
        else float(t < command.stop_time)
    return min(up, down)


def commanded_velocity(command: WalkCommand, start: float, t: float, yaw: float):
    """(v_W (2), yaw rate) commanded at t with the heading `yaw` (rad)."""
    s = command_scale(command, start, t)
    c, n = math.cos(yaw), math.sin(yaw)
    vx, vy = s * command.speed, s * command.lateral
    return np.array([c * vx - n * vy, n * vx + c * vy]), s * command.yaw_rate


class WalkingLegMpc(LegForceMpc):
    """Args: as LegForceMpc, plus the GaitSchedule and the WalkCommand."""

    def __init__(self, plant, params, soil, reference_depth: float, schedule: GaitSchedule, command: WalkCommand):
        super().__init__(plant, params, soil, reference_depth)
        self._schedule, self._command = schedule, command
        self._contact_port = self.DeclareVectorInputPort("contact", N_FEET)
        self._lo = np.tile(self._mpc.u_min, (self._mpc.Nc, 1))
        self._hi = np.tile(self._mpc.u_max, (self._mpc.Nc, 1))

    def _Stance(self, context) -> np.ndarray:
        return self._contact_port.Eval(context) > 0.5

    def _MoveBounds(self, context, stance):
        t, T = context.get_time(), self._T
        lo, hi = self._lo.copy(), self._hi.copy()
        plan = self._schedule.contact_plan(t + 0.5 * T, T, self._mpc.Nc)  # each move at its middle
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
        if started:  # advance the reference by the command over the tick
            v, wz = commanded_velocity(self._command, self._schedule.params.start_time, t, yaw)
            xd[S["p_ref"]][0:2] += v * T
            yaw += wz * T
            xd[S["q_ref"]] = RotationMatrix(RollPitchYaw(rpy.roll_angle(), rpy.pitch_angle(), yaw)).ToQuaternion().wxyz()
        p_ref = xd[S["p_ref"]]
        R_ref = RotationMatrix(Quaternion(xd[S["q_ref"]]))
        r = np.zeros((self._mpc.N, NX))
        for k in range(self._mpc.N):
            tk = t + (k + 1) * T
            v, wz = commanded_velocity(self._command, self._schedule.params.start_time, tk, yaw)
            r[k, 0:2] = v * (k + 1) * T
            r[k, 5] = wz * (k + 1) * T
            r[k, 8] = wz
            r[k, 9:11] = v
        return p_ref, R_ref, r

