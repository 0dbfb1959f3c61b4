"""VisualServoTarget: the arm's target corrected by what the camera sees, so that a calibration
error in the arm's kinematics (or the estimator's drift) does not become a steady-state error.

The arm MPC drives the gripper of its model to the target it is given. Every camera frame
(`rate`), this system compares the camera's gripper-to-target offset Delta_meas (trunk frame,
taken at t_c; the camera delivers frame k at its tick k + n, and this system, ticking with it,
reads it at tick k + n + 1) with the offset the controllers' model saw at t_c, Delta_model = R_hat^T (p_WT -
p_hat) - p_BE_model(q_encoders) (kept in a ring of the last n + 2 frames' values, so the latency is matched). Their difference e = Delta_meas - Delta_model is the model's error: where the
gripper truly is against where the model puts it; it is nearly constant while the arm moves.
It is filtered, c += gain (e - c), and the MPC is given p_WT + R_hat c: its model's gripper then
settles at c from the target, which puts the true gripper on it.

Ports: inputs `target` (3, m, world: the task's), `state` (the estimated [q; v]),
`measured_offset` (4: the camera's Delta and capture time); output `target` (3, m, world).
State (discrete): c (3), the ring of (t, Delta_model) (4 per frame).
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from locosoil.models.robots.robot import END_EFFECTOR
from locosoil.systems.multibody.leg_kinematics import rotation_from_quaternion



class VisualServoTarget(LeafSystem):
    """Args: plant (the controllers' model, finalized), rate (Hz, the camera's), gain (0..1 per
    frame), latency_frames n (the camera's), start_time (s): frames taken before it are not used
    (before it the task's target is not the one the camera sees: a fetch carries the gripper
    until its reach starts)."""

    def __init__(self, plant, rate: float, gain: float = 0.3, latency_frames: int = 1, start_time: float = 0.0):
        super().__init__()
        if not 0.0 < gain <= 1.0:
            raise ValueError(f"gain = {gain!r} is out of range: allowed 0 < gain <= 1")
        self._plant, self._gain, self._start = plant, float(gain), float(start_time)
        self._ctx = plant.CreateDefaultContext()
        self._ee = plant.GetFrameByName(END_EFFECTOR)
        self._nq = plant.num_positions()
        self._target = self.DeclareVectorInputPort("target", 3)
        self._state = self.DeclareVectorInputPort("state", plant.num_positions() + plant.num_velocities())
        self._meas = self.DeclareVectorInputPort("measured_offset", 4)
        self._ring = int(latency_frames) + 2  # frame k is read at tick k + n + 1: n + 2 entries hold it
        self._x = self.DeclareDiscreteState(np.concatenate([np.zeros(3), np.tile([-1.0, 0.0, 0.0, 0.0], self._ring)]))
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / rate, 0.0, self._Update)
        self.DeclareVectorOutputPort("target", 3, self._Output,
                                     {self.xd_ticket(), self._target.ticket(), self._state.ticket()})

    def model_offset(self, x, p_WT) -> np.ndarray:
        """Delta_model (m, trunk frame) from the estimated state x."""
        q = np.array(x[:self._nq], float)
        q[0:7] = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # the trunk frame as the world: p_BE from the joints
        self._plant.SetPositions(self._ctx, q)
        p_BE = self._ee.CalcPoseInWorld(self._ctx).translation()
        R = rotation_from_quaternion(x[0:4])
        return R.T @ (np.asarray(p_WT, float) - np.asarray(x[4:7])) - p_BE

    def _Update(self, context, discrete_state):
        xs = context.get_discrete_state(self._x).value()
        c, ring = xs[0:3].copy(), xs[3:].reshape(self._ring, 4)
        x = self._state.Eval(context)
        ring = np.vstack([ring[1:], np.concatenate([[context.get_time()], self.model_offset(x, self._target.Eval(context))])])
        meas = self._meas.Eval(context)
        if meas[3] >= max(self._start, 0.0):
            k = int(np.argmin(np.abs(ring[:, 0] - meas[3])))
            if abs(ring[k, 0] - meas[3]) < 1e-6:
                c += self._gain * ((meas[0:3] - ring[k, 1:4]) - c)
        discrete_state.get_mutable_vector(self._x).SetFromVector(np.concatenate([c, ring.ravel()]))

    def _Output(self, context, output):
        c = context.get_discrete_state(self._x).value()[0:3]
        x = self._state.Eval(context)
        output.SetFromVector(self._target.Eval(context) + rotation_from_quaternion(x[0:4]) @ c)
