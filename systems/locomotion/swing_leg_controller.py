"""SwingLegController: the swing legs of a walking gait, and the leg torques of all four legs.

Every `period` (2 ms: the swing foot's PD needs more than the MPC's 50 Hz) it reads the plant
state and the leg MPC's torques and, per foot:
- in a planned swing (GaitSchedule) that has not touched down yet: tracks the SwingTrajectory
  from where the foot lifted off to the foothold, re-planned every update (Raibert's rule with
  capture-point feedback, `raibert_foothold`), `touchdown_depth` below the surface, reached at
  `arrive_fraction` of the swing, in the foot's operational space: F = m_f a_d + K_p (p_d - p) +
  K_d (v_d - v), tau = tau_mpc + J^T F, where tau_mpc (zero force for a foot the MPC saw in
  swing) compensates the leg's gravity and Coriolis terms; from the arrival to the planned
  touchdown the target keeps reaching down at `reach_speed`; a foot still up then is treated as
  a stance foot that has not landed (below);
- touchdown is detected from what a robot senses: the leg's kinematics (encoders) and its
  commanded force: in the second half of the swing, the foot within `touchdown_height` of the
  ground it expects, stopped (moving down slower than `touchdown_speed`) while the commanded
  force pushes it down by more than `touchdown_force`; a foot that lands early becomes stance at
  once;
- in stance: the MPC's torques; a stance foot found `liftoff_height` above the ground it expects
  (bounced off a stiff soil, or not down yet) is not counted as stance: it reaches straight down;
  but one that the optional `foot_forces` input (the joint-torque force observer's, world) finds
  pressing on the ground by more than `stance_force` stays in stance wherever its kinematics put
  it: the robot's own height estimate can be off by centimetres (under `realistic` on a soil 10x
  softer than loose clay the EKF's trunk stood 24 mm high 0.3 s into the trot, every loaded foot
  looked lifted, and the robot fell flat).

The ground it expects is the one the robot sees (`terrain`: a height map from perception,
systems/sensing/terrain_view.py; None: flat at z = 0): the foothold's height, the stance checks'
ground under each foot, and the swing's apex, raised by how far the ground along the path rises
above both ends (a step's edge).

Ports: inputs `state` ([q; v]), `mpc_leg_torque` (12), optional `gait_clock` (2: the gait's
[start_time, stop_time] (s) from a StepTrigger, in place of the schedule's own), optional
`foot_forces` (12, N, world: the ground's force on each foot as the robot senses it); outputs `leg_torque` (12, N m), `contact`
(4, 1 = stance). State (discrete): per foot [swinging, t_liftoff, p_liftoff (3), touched-in-this-
window, stepping over an edge, the side its foothold was moved to off an edge], the held torques and
contact flags.
"""

import dataclasses
import math

import numpy as np
from pydrake.systems.framework import LeafSystem

from locosoil.models.robots.robot import LEG_NAMES
from locosoil.systems.locomotion.gait_schedule import GaitSchedule
from locosoil.systems.locomotion.swing_kernel import PARAMS, plan_feet, track_feet
from locosoil.systems.multibody.leg_kinematics import rotation_from_quaternion
from locosoil.systems.locomotion.step_trigger import clocked_schedule
from locosoil.systems.multibody.serial_leg import FIRST_ORIGIN, NominalFeet, RobotLegs, SerialChainArrays
from locosoil.systems.locomotion.walking_leg_mpc import WalkCommand, commanded_velocity
from locosoil.systems.sensing.terrain_view import EDGE_SLOPE, clear_foothold, steepest
from locosoil.systems.soil.ground_frames import NoMap

N_FEET = len(LEG_NAMES)
BELOW_GROUND = {"trot": 0.0, "pace": 0.01, "walk": 0.0, "stand": 0.0}  # m, SwingParams.below_ground
PER_FOOT = 8  # [swinging, t_liftoff, p_liftoff x, y, z, touched, stepping over an edge, foothold side]


@dataclasses.dataclass
class SwingParams:
    period: float = 0.002  # s, the swing controller's update
    kp: float = 4000.0  # N/m, the foot's position gain
    kd: float = 120.0  # N s/m
    foot_mass: float = 1.5  # kg, the feedforward's effective mass of a swinging foot
    reach_speed: float = 0.3  # m/s, how fast a late foot keeps reaching down
    touchdown_force: float = 20.0  # N, commanded downward force that, with a stopped foot, is contact
    touchdown_speed: float = 0.05  # m/s
    touchdown_height: float = 0.01  # m: a foot this close to the ground it expects (or below) may have landed
    liftoff_height: float = 0.02  # m: a stance foot this far above the ground it expects has bounced off
    stance_force: float = 60.0  # N, the sensed normal force above which a stance foot is down wherever it looks
    arrive_fraction: float = 0.8  # the planned path reaches the foothold at this fraction of the swing
    below_ground: float = None  # m, the path's end below the expected ground; None: the gait's
    # (BELOW_GROUND: a trot lands softly at the ground, 1 cm below bounced on gravel; a pace, whose
    # lateral pairs rock the trunk, needs the firmer landing of 1 cm below)
    trunk_height: float = 0.735  # m, for the capture-point gain sqrt(h / g)


class SwingLegController(LeafSystem):
    """Args: plant (finalized; its leg chains), schedule (GaitSchedule), command (WalkCommand),
    params (SwingParams), terrain (the ground's shape as the robot sees it, or None: flat),
    foot_radii (m per foot, LEG_NAMES order: spheres whose lowest points meet the ground; None:
    point feet), stance (4 x 2, m: the feet's nominal points in the trunk's frame, where Raibert's
    rule puts them at zero speed; None: NominalFeet, each leg hanging straight)."""

    def __init__(self, plant, schedule: GaitSchedule, command: WalkCommand, params: SwingParams = None,
                 terrain=None, foot_radii=None, stance=None):
        super().__init__()
        self._terrain = terrain
        # A map with step edges: footholds kept off them and swings over them (terrain_view).
        self._edges = terrain is not None and terrain.steepest() > EDGE_SLOPE
        self._p = dataclasses.replace(params or SwingParams())
        if self._p.below_ground is None:
            self._p.below_ground = BELOW_GROUND[schedule.params.gait]
        self._schedule, self._command = schedule, command
        # The feet's kinematics, compiled (the legs as serial chains; ~15x cheaper from here than
        # leg_kinematics.foot_kinematics in Python); `_fk` is its scratch output.
        self._fk_args = SerialChainArrays(plant, RobotLegs(plant, foot_radii))
        self._fk = np.zeros((N_FEET, 9))
        self._J = np.zeros((N_FEET, 3, 3))  # scratch: the legs' world Jacobians (serial_leg_jacobians_world)
        # The ground as the kernels read it, the gains (swing_kernel.PARAMS; the gait's four are set
        # per update from the clocked schedule) and the passes' scratch.
        self._ground = NoMap()[0:2] if terrain is None else terrain.kernel_arrays()
        self._prm = np.array([getattr(self._p, k) for k in PARAMS[:11]] + [0.0] * 4)
        self._windows, self._v_cmd = np.zeros((N_FEET, 2)), np.zeros((N_FEET, 2))
        self._xy, self._swinging, self._path = np.zeros((N_FEET, 2)), np.zeros(N_FEET), np.zeros((3, 3))
        self._not_pressing = np.zeros(N_FEET, bool)
        # m, the feet's nominal points in the trunk's frame (the paper robot's hips), drawn in to
        # the gait's stance width (a pace's half)
        feet = (NominalFeet(plant) if stance is None else np.asarray(stance, float)) * [1.0, schedule.stance_width]
        self._p_BH = np.c_[feet, self._fk_args[0][:, FIRST_ORIGIN][:, 2]]
        self._nq = plant.num_positions()
        self._state = self.DeclareVectorInputPort("state", plant.num_positions() + plant.num_velocities())
        self._mpc = self.DeclareVectorInputPort("mpc_leg_torque", 3 * N_FEET)
        self._clock = self.DeclareVectorInputPort("gait_clock", 2)
        self._forces = self.DeclareVectorInputPort("foot_forces", 3 * N_FEET)
        self._feet = self.DeclareDiscreteState(PER_FOOT * N_FEET)
        self._tau = self.DeclareDiscreteState(3 * N_FEET)
        self._contact = self.DeclareDiscreteState(np.ones(N_FEET))
        self.DeclarePeriodicDiscreteUpdateEvent(self._p.period, 0.0, self._Update)
        self.DeclareStateOutputPort("leg_torque", self._tau)
        self.DeclareStateOutputPort("contact", self._contact)
        # Its kernels loaded now (one update of a context of its own), not at a run's first update.
        warm = self.CreateDefaultContext()
        self._state.FixValue(warm, plant.GetPositionsAndVelocities(plant.CreateDefaultContext()))
        self._mpc.FixValue(warm, np.zeros(3 * N_FEET))
        self._Update(warm, warm.get_mutable_discrete_state())

    def _Update(self, context, discrete_state):
        p, t = self._p, context.get_time()
        schedule = clocked_schedule(self._schedule, self._clock, context)
        x = self._state.Eval(context)
        tau = self._mpc.Eval(context)  # Eval gives its own copy, written below
        feet = context.get_discrete_state(self._feet).CopyToVector()
        contact, W, v_cmd = np.ones(N_FEET), self._windows, self._v_cmd
        R_WB = rotation_from_quaternion(x[0:4])
        yaw = math.atan2(R_WB[1, 0], R_WB[0, 0])
        commands = {}  # the command at each touchdown time asked (both feet of a pair share one)
        schedule.swing_windows(t, W)  # NaN rows: in stance
        for i in range(N_FEET):
            t_td = W[i, 1]
            if math.isnan(t_td):
                continue
            if t_td not in commands:
                commands[t_td] = commanded_velocity(self._command, schedule.params.start_time, t_td, yaw)[0]
            v_cmd[i] = commands[t_td]
        pressing = (self._forces.Eval(context)[2::3] > p.stance_force if self._forces.HasValue(context)
                    else self._not_pressing).astype(float)
        prm = self._prm
        prm[11], prm[12], prm[13], prm[14] = (schedule.stance_duration(), schedule.params.touchdown_depth,
                                              schedule.params.swing_height, schedule.params.max_step)
        plan_feet(x, self._nq, *self._fk_args, R_WB, t, W, v_cmd, pressing, feet, tau, contact, prm, self._p_BH,
                  *self._ground, self._fk, self._J, self._xy, self._swinging)
        if self._edges:  # off the edges, along the command (or the heading)
            for i in np.flatnonzero(self._swinging):
                s = feet[PER_FOOT * i:PER_FOOT * (i + 1)]
                n = math.hypot(v_cmd[i, 0], v_cmd[i, 1])
                self._xy[i], s[7] = clear_foothold(self._terrain, self._xy[i], v_cmd[i] / n if n > 1e-6 else
                                                   (math.cos(yaw), math.sin(yaw)), side=s[7])
                if steepest(self._terrain, s[2:4], self._xy[i]) > EDGE_SLOPE:
                    s[6] = 1.0  # an edge on the way: this swing steps over (latched until the next lift-off)
        track_feet(t, W, feet, tau, contact, prm, *self._ground, self._fk, self._J, self._xy, self._swinging,
                   self._path)
        discrete_state.get_mutable_vector(self._feet).SetFromVector(feet)
        discrete_state.get_mutable_vector(self._tau).SetFromVector(tau)
        discrete_state.get_mutable_vector(self._contact).SetFromVector(contact)
