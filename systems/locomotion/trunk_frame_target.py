"""TrunkFrameTarget: a point fixed in the trunk frame, expressed in world: the arm's target while
the base walks (carry: the gripper held where it is relative to the trunk). Frozen, the point is
taken once, by an initialization event, with the trunk where it starts, and held in world (hold
while walking: the gripper should not move while the base walks). With `then` = (t_reach,
p_WT), from t_reach on the target is the world point p_WT and its velocity zero (fetch: carry
the gripper while walking to the stance, then reach).

With an orientation R_BT (the gripper's whole pose, issue 22), the target's orientation is
R_WB R_BT, and frozen or switched, R_WT (the `then`'s third entry) likewise.

Ports: input `state` ([q; v]); outputs `target` (3, m, world) = p_WB + R_WB p_BT and
`target_velocity` (3, m/s, world) = v_WB + w_WB x (R_WB p_BT) (zero when frozen); with R_BT,
`target_orientation` (4, quaternion wxyz of R_WB R_BT) and `target_angular_velocity` (3,
rad/s, world: w_WB, zero when frozen or switched).
State (frozen): the world point and orientation (discrete, set at initialization).
"""

import math

import numpy as np
from pydrake.math import RotationMatrix
from pydrake.systems.framework import LeafSystem

from locosoil.systems.multibody.leg_kinematics import rotation_from_quaternion


class TrunkFrameTarget(LeafSystem):
    """Args: p_BT (3, m): the point in the trunk frame; nq: the plant's position count; R_BT: its
    orientation in the trunk frame (3 x 3; None: a point target); then: (t_reach, p_WT[, R_WT])."""

    def __init__(self, p_BT, nq: int, nv: int, frozen: bool = False, then=None, R_BT=None):
        super().__init__()
        self._p_BT = np.asarray(p_BT, float)
        self._p_BT_list = self._p_BT.tolist()
        self._then = None if then is None else (float(then[0]), np.asarray(then[1], float).reshape(3),
                                                *([np.asarray(then[2], float)] if len(then) > 2 else []))
        if self._then is not None and frozen:
            raise ValueError("a frozen target cannot also switch to a world point (then)")
        self._state = self.DeclareVectorInputPort("state", nq + nv)
        if R_BT is not None:
            self._R_BT = np.asarray(R_BT, float)
            if self._then is not None and len(self._then) < 3:
                raise ValueError("an oriented target switches to an oriented world pose: then = (t, p_WT, R_WT)")
            if frozen:
                self._held_q = self.DeclareDiscreteState(4)
                self.DeclareInitializationDiscreteUpdateEvent(
                    lambda c, ds: ds.get_mutable_vector(self._held_q).SetFromVector(self._Orientation(c)))
                self.DeclareStateOutputPort("target_orientation", self._held_q)
                self.DeclareVectorOutputPort("target_angular_velocity", 3, lambda c, o: o.SetFromVector(np.zeros(3)))
            else:
                self.DeclareVectorOutputPort("target_orientation", 4,
                                             lambda c, o: o.SetFromVector(self._Orientation(c)))
                self.DeclareVectorOutputPort("target_angular_velocity", 3, self._AngularVelocity)
        if frozen:
            self._held = self.DeclareDiscreteState(3)
            self.DeclareInitializationDiscreteUpdateEvent(
                lambda c, ds: ds.get_mutable_vector(self._held).SetFromVector(self._Point(c)))
            self.DeclareStateOutputPort("target", self._held)
            self.DeclareVectorOutputPort("target_velocity", 3, lambda c, o: o.SetFromVector(np.zeros(3)))
        else:
            self.DeclareVectorOutputPort("target", 3, lambda c, o: o.SetFromVector(self._Point(c)))
            self.DeclareVectorOutputPort("target_velocity", 3, self._Velocity)
        self._nq = nq

    def _Velocity(self, context, output):
        if self._Switched(context):
            output.SetFromVector(np.zeros(3))
            return
        x = self._state.Eval(context)
        r = self._Offset(x)  # R_WB p_BT
        wx, wy, wz, *v = x[self._nq:self._nq + 6].tolist()
        output.SetFromVector([v[0] + wy * r[2] - wz * r[1], v[1] + wz * r[0] - wx * r[2],
                              v[2] + wx * r[1] - wy * r[0]])  # v_WB + w_WB x r

    def _Switched(self, context) -> bool:
        return self._then is not None and context.get_time() >= self._then[0]

    def _Offset(self, x):
        """R_WB p_BT (3 floats, m) at plant state x: the quaternion's rotation of p_BT in plain floats,
        r = p + w t + q_v x t with t = 2 q_v x p (it runs twice a fast tick; no matrix built)."""
        w, a, b, c = x[0:4].tolist()
        n = 1.0 / math.sqrt(w * w + a * a + b * b + c * c)
        w, a, b, c = w * n, a * n, b * n, c * n
        p0, p1, p2 = self._p_BT_list
        t0, t1, t2 = 2.0 * (b * p2 - c * p1), 2.0 * (c * p0 - a * p2), 2.0 * (a * p1 - b * p0)
        return [p0 + w * t0 + b * t2 - c * t1, p1 + w * t1 + c * t0 - a * t2, p2 + w * t2 + a * t1 - b * t0]

    def _Orientation(self, context):
        """The quaternion wxyz of R_WB R_BT (or of the switched-to R_WT)."""
        if self._Switched(context):
            return RotationMatrix(self._then[2]).ToQuaternion().wxyz()
        R_WB = rotation_from_quaternion(self._state.Eval(context)[0:4])
        return RotationMatrix(R_WB @ self._R_BT).ToQuaternion().wxyz()

    def _AngularVelocity(self, context, output):
        output.SetFromVector(np.zeros(3) if self._Switched(context) else self._state.Eval(context)[self._nq:self._nq + 3])

    def _Point(self, context):
        if self._Switched(context):
            return self._then[1].copy()
        x = self._state.Eval(context)
        r = self._Offset(x)
        return np.array([x[4] + r[0], x[5] + r[1], x[6] + r[2]])
