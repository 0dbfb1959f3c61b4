"""TrunkStateEstimator: a kinematic-inertial EKF of the trunk (Bloesch et al. 2013, RSS) from the
IMU, the joint encoders and the stance flags; it gives the controllers the state they read.

Filter state: trunk position p (m, world), velocity v (m/s, world), orientation R_WB (a unit
quaternion), the four feet's positions f_i (m, world), the accelerometer's and gyroscope's
biases b_a, b_w. Error state (27): [dp, dv, dtheta (body frame: R = R_hat Exp(dtheta)), df_1..4,
db_a, db_w].
- predict, every period h (the IMU's), from the IMU: w = w_m - b_w, a = a_m - b_a,
  p += v h + (R a + g) h^2 / 2, v += (R a + g) h, R = R Exp(w h); the feet stay. Process noise:
  the IMU's densities on dv and dtheta, the biases' random walks, and on each foot `foot_noise`
  (m/sqrt(s); a foot not measured is reset anyway, below): on soil a stance foot is not fixed,
  it sinks and slips (measured: up to 2 mm of sinkage and 2-15 mm of slip per stance on the
  Table I soils), so the filter lets it move by that much instead of trusting a fixed point;
- update, every period, per stance foot i, from the encoders through the controllers' leg
  kinematics: the foot in the trunk frame s_i = R^T (f_i - p) (noise `kinematic_noise`, m), and
  the foot's velocity zero: v + R (w x s_i + J_i q_dot) = 0 (noise `foot_velocity_noise`, m/s:
  the soil's sinkage and slip rates);
- the ground (`ground_noise`): each still foot's height is measured as the ground's under it
  (flat: z = 0; on a ground map, the map the robot sees, `terrain`) plus the feet's mean offset
  from it at the start (their sinkage), so the height does not drift with the soil's unobserved
  sinkage and rebound; walking (the `foot_forces` input), each touchdown is measured on the map,
  the offset only under feet that did not sink since, and the slip gate is per axis (EstimatorParams);
- a foot in swing (stance flag 0), or down for less than `stance_settle`, is not measured: its
  position is reset each update to where the kinematics put it, with `swing_reset` (m) of
  uncertainty and no correlation, so it lands as a fresh point; a settled foot whose velocity
  residual exceeds `slip_gate` slides: it is neither measured nor reset that update, except,
  walking, when every settled foot slides: then their points are measured, not their velocities;
- the trunk's height above the ground (`trunk_height_above_ground`, a TerrainRangeSensor's, when
  connected): each new sample against p_z - h(p_x, p_y) on the map it sees (`range_noise`).
Horizontal position and yaw are not observable (they drift); height (with the ground
measurement), roll, pitch, velocity and the biases are.
The world frame is the robot's start: at initialization the filter takes the plant's initial
trunk pose (input `state`, read only then, as a robot's odometry frame is defined at boot).

Ports: inputs `measured_acceleration`, `measured_angular_velocity` (3, IMU at the trunk's origin,
trunk frame), `joint_positions`, `joint_velocities` (18, encoders), `contact` (4, 1 = stance;
optional: all stance), `foot_forces` (12, N, world: the force observer's; optional),
`trunk_height_above_ground` (2, optional), `state` (the plant's, initialization only); output `estimated_state` ([q; v] in the plant's layout: the filter's
trunk, the encoders' joints). State (discrete): [p, v, quaternion, f (12), b_a, b_w], P (27 x 27).
"""

import dataclasses
import math

import numpy as np
from pydrake.math import RotationMatrix
from pydrake.systems.framework import LeafSystem

from locosoil.models.robots.robot import LEG_NAMES
from locosoil.systems.multibody.leg_kinematics import (LegChain, exp_so3, foot_kinematics, quaternion_from_rotation,
                                                     rotation_from_quaternion, skew)
from locosoil.systems.multibody.serial_leg import SerialChainArrays, serial_foot_kinematics
from locosoil.systems.sensing.foot_measurements import NE, foot_blocks, reset_along_normal
from locosoil.systems.sensing.terrain_view import gradient, height

N_FEET = len(LEG_NAMES)
_DOWN_AT_START, _LIFTED, _AIRBORNE, _TOUCHED = 0.0, 1.0, 2.0, 3.0  # a foot's touchdown state (`foot_forces`)
GRAVITY_W = np.array([0.0, 0.0, -9.81])


@dataclasses.dataclass
class EstimatorParams:
    # The process noise of the IMU's readings, above the datasheet's densities (ImuParams: 1.5e-3,
    # 2.5e-4) to cover the one-sample lag of the reading and the unmodelled vibration: with the
    # datasheet's, a 20 mm/s velocity error took seconds to be corrected.
    accel_noise: float = 0.05  # m/s^2/sqrt(Hz)
    gyro_noise: float = 2e-3  # rad/s/sqrt(Hz)
    accel_bias_walk: float = 1e-4  # m/s^2/sqrt(s)
    gyro_bias_walk: float = 1e-5  # rad/s/sqrt(s)
    foot_noise: float = 0.01  # m/sqrt(s), a stance foot's drift on soil
    kinematic_noise: float = 0.002  # m, s_i from the encoders and the model's link lengths
    foot_velocity_noise: float = 0.05  # m/s, a stance foot's speed on soil (sinking, slipping)
    swing_reset: float = 0.01  # m
    # A foot counts as a still point only `stance_settle` s after its stance flag rose (on sand a
    # trot's landing foot still moves at 0.3 m/s for 30-60 ms after it is flagged down), and only
    # while its velocity residual stays under `slip_gate` (m/s; beyond, it slips or lifts). The
    # residual holds the filter's own velocity error: at 0.1 m/s, once that passed 0.1 on the
    # transition course's dry sand every foot was locked out (drift 4.0-5.3 % of 8 m).
    stance_settle: float = 0.05  # s
    slip_gate: float = 0.15  # m/s
    # Flat ground: each still foot's height is also measured as the ground's at the start (the feet's
    # mean height at initialization), with `ground_noise` (m). Height is otherwise unobservable, and
    # on soil each stance adds its sinkage and rebound: without it, 24-66 mm over 5 m on gravel. 0: off.
    ground_noise: float = 0.005  # m
    # With `foot_forces` (the force observer's), for feet on soil that sinks (dry sand: 60-100 mm
    # a stance, at up to 0.3 m/s):
    # - a landing foot is on the surface when its sensed normal force exceeds `touch_force` (N)
    #   with the foot stopped along the normal (slower than `sink_gate`), the load held until the
    #   swing legs flag the touchdown: its kinematic point then is measured on the map
    #   (`ground_noise`). Measured on the realistic transition course: at 30 N, or at 100 N on a
    #   foot still moving in, the swing's transients (30-300 N, 10-20 mm above the ground) stood
    #   the trunk 10-30 mm low. The start's offset is measured only under feet down since the
    #   start, or whose state sank less than `shallow_depth` (m) since their touch (on dry sand
    #   the offset pulled the estimate up 60-100 mm; Table I's static sinkage is 1-3 mm);
    # - the slip gate is per axis of the ground's frame: a foot whose tangential residual exceeds
    #   `slip_gate` slides (not measured); when every settled foot slides, their points are
    #   measured (foot_noise lets them move), not their velocities. Dry sand's stance feet slide at
    #   0.2-0.4 m/s to and fro, 5.8 mm a stance: left out, every foot was out for up to 1 s with a
    #   0.2 m/s error held (realistic transition, 25 seeds: 2.58 % at worst; now 1.97 %). One whose
    #   normal residual exceeds `sink_gate` (m/s) sinks: its tangential rows are measured, its
    #   normal coordinate reset to the kinematics.
    touch_force: float = 100.0  # N
    shallow_depth: float = 0.005  # m
    sink_gate: float = 0.05  # m/s (foot_velocity_noise: a foot sinking faster is no still point)
    # With `trunk_height_above_ground` (a TerrainRangeSensor's): each sample measures the trunk's
    # height above the map it sees, with `range_noise` (m: the sensor's 5 mm and the map's error).
    range_noise: float = 0.012  # m
    initial_position_sigma: float = 0.005  # m per horizontal axis: the start is known to this (1 sigma)
    initial_tilt_sigma: float = 0.0035  # rad (0.2 deg) roll and pitch: an IMU-levelled start
    initial_yaw_sigma: float = 0.0087  # rad (0.5 deg)
    initial_accel_bias_sigma: float = 0.05  # m/s^2, the bias's prior
    initial_gyro_bias_sigma: float = 0.005  # rad/s


class TrunkStateEstimator(LeafSystem):
    """Args: plant (the controllers' model, finalized: its leg chains), params, period (s: the
    IMU's output period, which each prediction integrates over), terrain (the ground's shape as the
    robot sees it, a HeightMap, or None: flat at z = 0); legs: another robot's
    (serial_leg.RobotLegs: its serial chains, each foot's point the sphere's lowest in the trunk
    frame), None: the paper robot's LegChains."""

    def __init__(self, plant, params: EstimatorParams = None, period: float = 0.002, terrain=None, seed: int = 0,
                 legs=None):
        super().__init__()
        self._seed = int(seed)
        self._terrain = terrain
        self._p = params or EstimatorParams()
        self._h = float(period)
        self._chains = [LegChain(plant, leg) for leg in LEG_NAMES] if legs is None else None
        self._serial = None if legs is None else SerialChainArrays(plant, legs)
        self._nq, self._nv = plant.num_positions(), plant.num_velocities()
        nj = self._nq - 7
        self._a = self.DeclareVectorInputPort("measured_acceleration", 3)
        self._w = self.DeclareVectorInputPort("measured_angular_velocity", 3)
        self._qj = self.DeclareVectorInputPort("joint_positions", nj)
        self._vj = self.DeclareVectorInputPort("joint_velocities", nj)
        self._contact = self.DeclareVectorInputPort("contact", N_FEET)
        self._forces = self.DeclareVectorInputPort("foot_forces", 3 * N_FEET)
        self._truth = self.DeclareVectorInputPort("state", self._nq + self._nv)
        self._range = self.DeclareVectorInputPort("trunk_height_above_ground", 2)
        # A unit quaternion before the initialization event sets the state: an output evaluated
        # earlier (another system's initialization reading the controllers) is finite.
        self._x = self.DeclareDiscreteState(np.r_[np.zeros(6), 1.0, np.zeros(21)])
        # s: when each stance flag rose (-inf: down from the start; NaN: in swing)
        self._since = self.DeclareDiscreteState(np.full(N_FEET, -np.inf))
        self._ground = self.DeclareDiscreteState(1)  # m, the feet's mean height above the ground at the start
        # per foot (with `foot_forces`): [state: 0 down since the start, 1 lifted, 2 unloaded in the air,
        # 3 landed; a touch candidate (1/0); its residual map - z and its point's z (m)]
        self._touch = self.DeclareDiscreteState(np.zeros(4 * N_FEET))
        self._P = self.DeclareDiscreteState(NE * NE)
        self._range_t = self.DeclareDiscreteState([-np.inf])  # s, the last range sample taken
        self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(self._h, 0.0, self._Update)
        p, h = self._p, self._h
        densities = [1e-10, p.accel_noise ** 2, p.gyro_noise ** 2, p.foot_noise ** 2, p.accel_bias_walk ** 2,
                     p.gyro_bias_walk ** 2]  # [dp, dv, dtheta, df, db_a, db_w]
        self._Q = np.diag(np.repeat(densities, [3, 3, 3, 12, 3, 3]) * h)  # the process noise over one period
        self.DeclareVectorOutputPort("estimated_state", self._nq + self._nv, self._Output,
                                     {self.xd_ticket(), self._qj.ticket(), self._vj.ticket(), self._w.ticket()})

    # ---- kinematics in the trunk frame ------------------------------------------------------
    def _feet_in_trunk(self, qj, vj):
        """(s_i, J_i q_dot) per foot (4 x 3 each, trunk frame) from the encoders."""
        x = np.zeros(self._nq + self._nv)
        x[0] = 1.0
        x[7:self._nq] = qj
        x[self._nq + 6:] = vj
        if self._serial is not None:
            out = np.zeros((N_FEET, 9))
            serial_foot_kinematics(x, self._nq, *self._serial, out)
            return out[:, 3:6].copy(), out[:, 6:9].copy()
        P, U = foot_kinematics(self._chains, x.tolist(), self._nq)
        return np.array(P), np.array(U)

    def _Initialize(self, context, discrete_state):
        x = self._truth.Eval(context)
        # The start pose drawn around the truth (the truth is read here only, to draw it): x, y
        # and the attitude; the height is what the robot measures standing on the ground it sees
        # (its feet, by kinematics from the drawn attitude, on the map: their mean height on it 0).
        prm = self._p
        rng = np.random.default_rng([self._seed, 0xE0F])
        dtheta = np.array([prm.initial_tilt_sigma, prm.initial_tilt_sigma, prm.initial_yaw_sigma]) * rng.standard_normal(3)
        R = rotation_from_quaternion(x[0:4]) @ exp_so3(dtheta)
        p = np.asarray(x[4:7], float) + prm.initial_position_sigma * np.append(rng.standard_normal(2), 0.0)
        s, _ = self._feet_in_trunk(x[7:self._nq], np.zeros(self._nv - 6))
        f = (p[:, None] + R @ s.T).T
        p[2] -= float(np.mean([f[i, 2] - height(self._terrain, f[i, 0], f[i, 1]) for i in range(N_FEET)]))
        f = (p[:, None] + R @ s.T).T.ravel()
        xe = np.concatenate([p, x[self._nq + 3:self._nq + 6], RotationMatrix(R).ToQuaternion().wxyz(), f, np.zeros(6)])
        P0 = np.full(NE, 1e-8)
        P0[0:2] = max(prm.initial_position_sigma, 1e-4) ** 2
        P0[2] = 1e-3 ** 2  # m: the height from the feet on the map (their sinkage, the map's error)
        P0[6:9] = np.array([max(prm.initial_tilt_sigma, 1e-4)] * 2 + [max(prm.initial_yaw_sigma, 1e-4)]) ** 2
        P0[9:21] = max(prm.initial_position_sigma, 1e-4) ** 2  # the feet: from the drawn pose
        P0[3:6] = 0.01 ** 2  # m/s: the robot may be moving at the start
        P0[21:24] = self._p.initial_accel_bias_sigma ** 2
        P0[24:27] = self._p.initial_gyro_bias_sigma ** 2
        under = np.array([height(self._terrain, f[3 * i], f[3 * i + 1]) for i in range(N_FEET)])
        for group, value in ((self._x, xe), (self._P, np.diag(P0).ravel()), (self._ground, [np.mean(f[2::3] - under)]),
                             (self._since, np.full(N_FEET, -np.inf)), (self._touch, np.zeros(4 * N_FEET)),
                             (self._range_t, [-np.inf])):
            discrete_state.get_mutable_vector(group).SetFromVector(value)

    def _Stance(self, context) -> np.ndarray:
        return self._contact.Eval(context) > 0.5 if self._contact.HasValue(context) else np.ones(N_FEET, bool)

    def _Update(self, context, discrete_state):
        prm, h = self._p, self._h
        xe = context.get_discrete_state(self._x).value().copy()
        P = context.get_discrete_state(self._P).value().reshape(NE, NE).copy()
        p, v, R = xe[0:3], xe[3:6], rotation_from_quaternion(xe[6:10])
        f, ba, bw = xe[10:22].reshape(N_FEET, 3), xe[22:25], xe[25:28]
        w_m, a_m = self._w.Eval(context), self._a.Eval(context)
        if not (np.all(np.isfinite(w_m)) and np.all(np.isfinite(a_m))):
            return  # no IMU sample yet (the first is taken at this same instant): hold the prior
        w, a = w_m - bw, a_m - ba
        t = context.get_time()
        flags = self._Stance(context)
        prev = context.get_discrete_state(self._since).value()
        since = np.where(flags, np.where(np.isnan(prev), t, prev), np.nan)  # NaN: in swing
        discrete_state.get_mutable_vector(self._since).SetFromVector(since)
        stance = flags.copy()  # since is NaN exactly where the flag is down
        stance[stance] = t - since[stance] >= prm.stance_settle - 1e-9
        # ---- predict ----
        aW = R @ a + GRAVITY_W
        p = p + v * h + 0.5 * aW * h * h
        v = v + aW * h
        dR = exp_so3(w * h)
        R_new = R @ dR
        F = np.eye(NE)
        F[0:3, 3:6] = np.eye(3) * h
        F[0:3, 6:9] = -0.5 * R @ skew(a) * h * h
        F[0:3, 21:24] = -0.5 * R * h * h
        F[3:6, 6:9] = -R @ skew(a) * h
        F[3:6, 21:24] = -R * h
        F[6:9, 6:9] = dR.T
        F[6:9, 24:27] = -np.eye(3) * h
        P = F @ P @ F.T + self._Q
        R = R_new
        # ---- swing feet: reset to the kinematics ----
        s, Jqd = self._feet_in_trunk(self._qj.Eval(context), self._vj.Eval(context))
        for i in np.nonzero(~stance)[0]:
            c = slice(9 + 3 * i, 12 + 3 * i)
            f[i] = p + R @ s[i]
            P[c, :] = 0.0
            P[:, c] = 0.0
            P[c, c] = np.eye(3) * prm.swing_reset ** 2
        # ---- update: stance feet's positions in the trunk frame and zero velocities ----
        if self._forces.HasValue(context):  # walking: the touchdowns, the gate per axis
            H, r, Rn, f, P = self._WalkingRows(context, discrete_state, p, v, R, w, s, Jqd, f, P, flags, stance,
                                               ~flags & ~np.isnan(prev))
        else:
            H, r, Rn = self._StandingRows(context, p, v, R, w, s, Jqd, f, stance)
        y = self._range.Eval(context) if self._range.HasValue(context) else (np.nan, np.nan)
        if y[1] > context.get_discrete_state(self._range_t).value()[0]:  # a new range sample
            discrete_state.get_mutable_vector(self._range_t).SetFromVector([y[1]])
            Hh = np.zeros((1, NE))
            gx, gy = gradient(self._terrain, p[0], p[1])
            Hh[0, 0:3] = [-gx, -gy, 1.0]
            H, r = np.vstack([H.reshape(-1, NE), Hh]), np.append(r, y[0] - p[2] + height(self._terrain, p[0], p[1]))
            Rn = np.append(Rn, prm.range_noise ** 2)
        if len(r):
            S = H @ P @ H.T + np.diag(Rn)
            K = np.linalg.solve(S, H @ P).T
            dx = K @ r
            IKH = np.eye(NE) - K @ H
            P = IKH @ P @ IKH.T + (K * Rn) @ K.T  # Joseph form
            p = p + dx[0:3]
            v = v + dx[3:6]
            R = R @ exp_so3(dx[6:9])
            f = f + dx[9:21].reshape(N_FEET, 3)
            ba = ba + dx[21:24]
            bw = bw + dx[24:27]
        P = 0.5 * (P + P.T)
        xe = np.concatenate([p, v, quaternion_from_rotation(R), f.ravel(), ba, bw])
        discrete_state.get_mutable_vector(self._x).SetFromVector(xe)
        discrete_state.get_mutable_vector(self._P).SetFromVector(P.ravel())

    def _StandingRows(self, context, p, v, R, w, s, Jqd, f, stance):
        """(H, r, noise variances) of the settled stance feet: positions in the trunk frame, zero
        velocities (the slip gate on the whole residual) and heights at the start's offset."""
        prm = self._p
        for i in np.nonzero(stance)[0]:  # the slip gate
            if np.linalg.norm(v + R @ (np.cross(w, s[i]) + Jqd[i])) > prm.slip_gate:
                stance[i] = False
        legs = np.nonzero(stance)[0]
        m = len(legs)
        ng = m if prm.ground_noise > 0 else 0
        H = np.zeros((6 * m + ng, NE))
        r = np.zeros(6 * m + ng)
        Rn = np.zeros(6 * m + ng)
        offset = context.get_discrete_state(self._ground).value()[0]
        for k, i in enumerate(legs[:ng]):  # f_z,i = the ground's height under it (+ the start's offset)
            z, (gx, gy) = height(self._terrain, f[i, 0], f[i, 1]), gradient(self._terrain, f[i, 0], f[i, 1])
            H[6 * m + k, 9 + 3 * i:12 + 3 * i] = [-gx, -gy, 1.0]
            r[6 * m + k] = z + offset - f[i, 2]
            Rn[6 * m + k] = prm.ground_noise ** 2
        for k, i in enumerate(legs):
            kin, vel = foot_blocks(p, v, R, w, s, Jqd, f, i)
            H[3 * k:3 * k + 3], r[3 * k:3 * k + 3] = kin
            H[3 * m + 3 * k:3 * m + 3 * k + 3], r[3 * m + 3 * k:3 * m + 3 * k + 3] = vel
            Rn[3 * k:3 * k + 3] = prm.kinematic_noise ** 2
            Rn[3 * m + 3 * k:3 * m + 3 * k + 3] = prm.foot_velocity_noise ** 2
        return H, r, Rn

    def _WalkingRows(self, context, discrete_state, p, v, R, w, s, Jqd, f, P, flags, stance, lifted):
        """(H, r, noise variances, f, P) of a walking robot's feet (EstimatorParams' `touch_force`,
        `sink_gate`): each touchdown's point on the map; each settled stance foot's position and
        zero velocity in the ground's frame under it, the normal rows left out of a sinking foot
        (its normal coordinate reset to the kinematics), a sliding foot left out (its point measured when
        every settled foot slides: the filter's velocity error, not a slide); with no range input,
        the start's offset under feet not lifted or sunk under `shallow_depth`. `lifted`: flags fell."""
        prm = self._p
        state = context.get_discrete_state(self._touch).value().copy()
        touch, cand, r_c, z_t = (state[k * N_FEET:(k + 1) * N_FEET] for k in range(4))
        forces = self._forces.Eval(context).reshape(N_FEET, 3)
        blocks = []  # (H rows, r, noise variance)
        offset = context.get_discrete_state(self._ground).value()[0]
        offset_rows = prm.ground_noise > 0 and not self._range.HasValue(context)
        sliding, held = [], False  # the settled feet past the slip gate; whether one was under it

        def point(i, T, n, pf, rows):
            """Appends settled foot i's point's rows (a sinking one's normal coordinate first reset
            to the kinematics: a still point in the tangent plane only); (H, r) of its velocity."""
            if rows == 2:
                reset_along_normal(f, P, i, n, pf, prm.swing_reset)
            (Hk, rk), vel = foot_blocks(p, v, R, w, s, Jqd, f, i)
            TB = (T @ R)[:rows]  # the trunk-frame residual's rows in the ground's frame
            blocks.append((TB @ Hk, TB @ rk, prm.kinematic_noise ** 2))
            return vel

        for i in range(N_FEET):
            pf = p + R @ s[i]  # the foot's point by the kinematics
            gx, gy = gradient(self._terrain, pf[0], pf[1])
            g = np.array([-gx, -gy, 1.0])
            n = g / math.sqrt(1.0 + gx * gx + gy * gy)
            load, vf = float(n @ forces[i]), v + R @ (np.cross(w, s[i]) + Jqd[i])  # N; the foot's velocity, m/s
            if lifted[i]:  # lift-off: a touch to come
                touch[i], cand[i] = _LIFTED, 0.0
            if touch[i] == _LIFTED and load < prm.touch_force:
                touch[i] = _AIRBORNE
            elif touch[i] == _AIRBORNE:
                if load < prm.touch_force:
                    cand[i] = 0.0  # a swing's transient, not the ground
                elif cand[i] == 0.0 and abs(n @ vf) < prm.sink_gate:
                    cand[i], r_c[i], z_t[i] = 1.0, height(self._terrain, pf[0], pf[1]) - pf[2], pf[2]  # loaded, stopped
                if flags[i] and cand[i] == 1.0:  # landed (the swing legs' flag): the candidate was the surface
                    touch[i] = _TOUCHED
                    Hg = np.zeros((1, NE))
                    Hg[0, 0:3] = g
                    Hg[0, 6:9] = -g @ R @ skew(s[i])
                    blocks.append((Hg, [r_c[i]], prm.ground_noise ** 2))
                elif stance[i]:
                    touch[i] = _TOUCHED  # settled with no load past touch_force: no touch measured
            if not stance[i]:
                continue
            t1 = np.array([1.0, 0.0, gx]) / math.sqrt(1.0 + gx * gx)
            T = np.array([t1, np.cross(n, t1), n])  # rows: the ground's frame under the foot (world)
            e = T @ vf
            rows = 2 if abs(e[2]) > prm.sink_gate else 3
            if math.hypot(e[0], e[1]) > prm.slip_gate:
                sliding.append((i, T, n, pf, rows))  # its point measured only if every settled foot slides
                continue
            Hv, rv = point(i, T, n, pf, rows)
            blocks.append((T[:rows] @ Hv, T[:rows] @ rv, prm.foot_velocity_noise ** 2))
            held = True
            c = slice(9 + 3 * i, 12 + 3 * i)
            shallow = touch[i] == _TOUCHED and cand[i] == 1.0 and z_t[i] - f[i, 2] < prm.shallow_depth
            if (touch[i] == _DOWN_AT_START or shallow) and rows == 3 and offset_rows:
                Hg = np.zeros((1, NE))
                Hg[0, c] = [-gx, -gy, 1.0]
                blocks.append((Hg, [height(self._terrain, f[i, 0], f[i, 1]) + offset - f[i, 2]], prm.ground_noise ** 2))
        for foot in (() if held else sliding):
            point(*foot)
        discrete_state.get_mutable_vector(self._touch).SetFromVector(state)
        if not blocks:
            return np.zeros((0, NE)), np.zeros(0), np.zeros(0), f, P
        H = np.vstack([b[0] for b in blocks])
        r = np.concatenate([np.asarray(b[1], float) for b in blocks])
        Rn = np.concatenate([np.full(len(b[1]), b[2]) for b in blocks])
        return H, r, Rn, f, P

    def _Output(self, context, output):
        xe = context.get_discrete_state(self._x).value()
        out = np.zeros(self._nq + self._nv)
        out[0:4] = xe[6:10]
        out[4:7] = xe[0:3]
        out[7:self._nq] = self._qj.Eval(context)
        R = rotation_from_quaternion(xe[6:10])
        w_m = self._w.Eval(context)
        out[self._nq:self._nq + 3] = R @ (w_m - xe[25:28]) if np.all(np.isfinite(w_m)) else 0.0
        out[self._nq + 3:self._nq + 6] = xe[3:6]
        out[self._nq + 6:] = self._vj.Eval(context)
        output.SetFromVector(out)
