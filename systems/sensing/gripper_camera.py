"""GripperCamera: a camera on the trunk that sees the target and the gripper.

Every 1 / `rate` s it takes a frame of the true scene: the gripper-to-target offset in the trunk
frame, Delta = R_WB^T (p_WT - p_WE) (m), with Gaussian noise of `noise` m per axis (drawn from
(seed, frame)); it is delivered `latency` s later, rounded up to whole frames (the image's
processing), with the time the frame was taken.

Hand-eye calibration. The offset is what an arm camera sees of the target from the gripper, known
only as well as the camera's calibration on the arm: it is seen as R_c Delta + t_c, a fixed
rotation R_c (a rotation vector of `hand_eye_rotation` rad per axis, 1 sigma) and offset t_c
(`hand_eye_position` m per axis), drawn once from the seed (1.5 mm and 0.2 deg by default, a
calibrated arm camera's). A servo on it converges where the seen offset is zero: t_c from the
target (the rotation error scales the offset, which vanishes there); ~2.6 mm for a 1.5 mm sigma.

Ports: inputs `state` (the true plant's [q; v]), `target` (3, m, world: the true target);
output `measured_offset` (4: Delta (3, m, trunk frame), the capture time (s); the time is -1
before the first frame arrives). State (discrete): the frames in flight and the delivered one.
"""

import dataclasses
import math

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RotationMatrix
from pydrake.systems.framework import LeafSystem

from locosoil.models.robots.robot import END_EFFECTOR, floating_body


@dataclasses.dataclass
class CameraParams:
    rate: float = 30.0  # Hz
    latency: float = 0.033  # s, capture to delivery (rounded up to whole frames; at least one)
    noise: float = 0.001  # m per axis, 1 sigma
    hand_eye_position: float = 0.0015  # m per axis, 1 sigma: the calibration's offset error
    hand_eye_rotation: float = 0.0035  # rad per axis, 1 sigma (0.2 deg): its rotation error


def _axis_angle(rotation_vector):
    """(angle, axis) of a rotation vector (rad), for AngleAxis."""
    r = np.asarray(rotation_vector, float)
    angle = float(np.linalg.norm(r))
    return angle, (r / angle if angle > 0 else np.array([1.0, 0.0, 0.0]))


def latency_frames(params: CameraParams) -> int:
    return max(1, int(math.ceil(params.latency * params.rate - 1e-9)))


class GripperCamera(LeafSystem):
    """Args: plant (the simulated robot's, finalized), params, seed."""

    def __init__(self, plant, params: CameraParams, seed: int):
        super().__init__()
        self._p, self._seed = params, int(seed)
        self._plant = plant
        self._ctx = plant.CreateDefaultContext()
        self._ee = plant.GetFrameByName(END_EFFECTOR)
        self._trunk = floating_body(plant).body_frame()
        self._n = latency_frames(params)
        rng = np.random.default_rng([self._seed, 0xCA1])  # the calibration: one draw per robot
        self.t_c = params.hand_eye_position * rng.standard_normal(3)
        self.R_c = RotationMatrix(AngleAxis(*_axis_angle(params.hand_eye_rotation * rng.standard_normal(3)))).matrix()
        self._state = self.DeclareVectorInputPort("state", plant.num_positions() + plant.num_velocities())
        self._target = self.DeclareVectorInputPort("target", 3)
        # [the n frames in flight (4 each, oldest first), the delivered frame (4)]
        init = np.tile([0.0, 0.0, 0.0, -1.0], self._n + 1)
        self._x = self.DeclareDiscreteState(init)
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / params.rate, 0.0, self._Update)
        self.DeclareVectorOutputPort("measured_offset", 4,
                                     lambda c, o: o.SetFromVector(c.get_discrete_state(self._x).value()[-4:]),
                                     {self.xd_ticket()})

    def true_offset(self, q, p_WT) -> np.ndarray:
        """Delta (m, trunk frame) with the plant at positions q."""
        self._plant.SetPositions(self._ctx, q)
        X_WB = self._trunk.CalcPoseInWorld(self._ctx)
        p_WE = self._ee.CalcPoseInWorld(self._ctx).translation()
        return X_WB.rotation().inverse() @ (np.asarray(p_WT, float) - p_WE)

    def seen_offset(self, q, p_WT) -> np.ndarray:
        """Delta as the miscalibrated camera gives it (before the frame's noise)."""
        return self.R_c @ self.true_offset(q, p_WT) + self.t_c

    def _Update(self, context, discrete_state):
        t = context.get_time()
        k = int(round(t * self._p.rate))
        x = context.get_discrete_state(self._x).value().reshape(self._n + 1, 4)
        q = self._state.Eval(context)[:self._plant.num_positions()]
        rng = np.random.default_rng([self._seed, 0xCA3, k])
        frame = np.concatenate([self.seen_offset(q, self._target.Eval(context)) + self._p.noise * rng.standard_normal(3),
                                [t]])
        flight = np.vstack([x[:self._n], frame[None]])  # n + 1 frames, oldest first
        delivered = flight[0]
        discrete_state.get_mutable_vector(self._x).SetFromVector(np.concatenate([flight[1:].ravel(), delivered]))
