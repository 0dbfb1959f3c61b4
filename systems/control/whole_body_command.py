"""The whole-body command's law: one actuation vector from the two MPCs, with torque limits.

    tau = clip([tau_leg; tau_arm] - D v_j + K_w (q_w* - q_w), -tau_max, tau_max)

with joint damping D (zero at rest, so it leaves the steady state untouched) and the wrist's PD
(the wrist's angles orient the gripper; they do not move the end effector, so the arm MPC does
not command them; its D part is the wrist's damping). It runs every plant step, because the
gripper's small inertia needs its PD faster than 50 Hz. The law is affine in the plant state,
so `WholeBodyCommandGains` gives it as matrices and the closed loop wires it from Drake's own
systems (Multiplexer, MatrixGain, Adder, Saturation: no Python per step);
`SaturationCounter` counts, every controller period, whether any actuator was at its limit.
"""

import dataclasses

import numpy as np
from pydrake.systems.framework import LeafSystem

from locosoil.models.robots.robot import N_ARM_WRIST, N_LEG_ACTUATORS, actuated_joint_indices, effort_limits


@dataclasses.dataclass
class WholeBodyCommandParams:
    leg_damping: float = 1.0  # N m s/rad
    arm_damping: float = 2.0  # N m s/rad, base_yaw, shoulder_pitch, elbow
    wrist_kp: float = 20.0  # N m/rad
    wrist_kd: float = 0.5  # N m s/rad
    period: float = 0.02  # s, the controllers' period (for the saturation count)


@dataclasses.dataclass(frozen=True)
class WholeBodyCommandGains:
    """tau_raw = tau_mpc + K x + k0 (x = [q; v], the plant state), then clipped to +-limit."""

    K: np.ndarray  # na x (nq + nv): -D on the joint velocities, -K_w on the wrist angles
    k0: np.ndarray  # na: K_w q_w* on the wrist rows (N m)
    limit: np.ndarray  # na, N m, the actuators' effort limits

    @staticmethod
    def Of(plant, params: WholeBodyCommandParams = None, wrist_pd: bool = True) -> "WholeBodyCommandGains":
        """The law's gains; wrist_pd False: the wrist only damped, its angles left to the arm MPC
        (the gripper's whole pose, ArmMotionMpc's `pose`)."""
        params = params or WholeBodyCommandParams()
        qi, vi = actuated_joint_indices(plant)
        nq, nv = plant.num_positions(), plant.num_velocities()
        n = len(qi)
        d = np.full(n, params.leg_damping)
        d[N_LEG_ACTUATORS:] = params.arm_damping
        wrist = np.arange(n - N_ARM_WRIST, n)  # the wrist: the arm's last joints
        d[wrist] = params.wrist_kd
        K = np.zeros((n, nq + nv))
        K[np.arange(n), nq + vi] = -d
        kp = params.wrist_kp if wrist_pd else 0.0
        K[wrist, qi[wrist]] -= kp
        stand = plant.GetDefaultPositions()  # the standing pose (AddRobot's, a spec's `standing`)
        k0 = np.zeros(n)
        k0[wrist] = kp * stand[qi[wrist]]
        return WholeBodyCommandGains(K, k0, effort_limits(plant))

    def ArmDamping(self, plant) -> np.ndarray:
        """The damping (N m s/rad) on the arm's joints, base to wrist (what the arm MPC's pose model
        takes in: ArmMotionMpc's `joint_damping`)."""
        _, vi = actuated_joint_indices(plant)
        arm = np.arange(N_LEG_ACTUATORS, len(vi))
        return -self.K[arm, plant.num_positions() + vi[arm]]

    def Apply(self, tau_mpc, x) -> np.ndarray:
        """The clipped actuation (N m) for MPC torques tau_mpc (na) at plant state x."""
        return np.clip(self.Raw(tau_mpc, x), -self.limit, self.limit)

    def Raw(self, tau_mpc, x) -> np.ndarray:
        return np.asarray(tau_mpc) + self.K @ np.asarray(x) + self.k0


class SaturationCounter(LeafSystem):
    """Counts the controller ticks at which any actuator's unclipped command reached its limit.

    Ports: input `raw_actuation` (na, N m, before the clip); output `saturation_count` (1).
    State: the count (discrete, reset at initialization), updated every `period` s."""

    def __init__(self, limit, period: float):
        super().__init__()
        self._limit = np.asarray(limit, float)
        self._raw = self.DeclareVectorInputPort("raw_actuation", len(self._limit))
        self._count = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._Count)
        self.DeclareInitializationDiscreteUpdateEvent(self._Reset)
        self.DeclareStateOutputPort("saturation_count", self._count)

    def _Count(self, context, discrete_state):
        at_limit = np.any(np.abs(self._raw.Eval(context)) >= self._limit)
        c = context.get_discrete_state(self._count).CopyToVector()[0]
        discrete_state.get_mutable_vector(self._count).SetAtIndex(0, c + float(at_limit))

    def _Reset(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._count).SetAtIndex(0, 0.0)
