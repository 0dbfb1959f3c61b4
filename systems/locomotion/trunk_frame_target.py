"""TrunkFrameTarget: a point fixed in the trunk frame, expressed in world: the arm's target while
the base walks (carry: the gripper held where it is relative to the trunk). Frozen, the point is
taken once, by an initialization event, with the trunk where it starts, and held in world (hold
while walking: the gripper should not move while the base walks). With `then` = (t_reach,
p_WT), from t_reach on the target is the world point p_WT and its velocity zero (fetch: carry
the gripper while walking to the stance, then reach).

Ports: input `state` ([q; v]); outputs `target` (3, m, world) = p_WB + R_WB p_BT and
`target_velocity` (3, m/s, world) = v_WB + w_WB x (R_WB p_BT) (zero when frozen).
State (frozen): the world point (discrete, set at initialization).
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from locosoil.systems.multibody.leg_kinematics import rotation_from_quaternion


class TrunkFrameTarget(LeafSystem):
    """Args: p_BT (3, m): the point in the trunk frame; nq: the plant's position count."""

    def __init__(self, p_BT, nq: int, nv: int, frozen: bool = False, then=None):
        super().__init__()
        self._p_BT = np.asarray(p_BT, float)
        self._p_BT_list = self._p_BT.tolist()
        self._then = None if then is None else (float(then[0]), np.asarray(then[1], float).reshape(3))
        if self._then is not None and frozen:
            raise ValueError("a frozen target cannot also switch to a world point (then)")
        self._state = self.DeclareVectorInputPort("state", nq + nv)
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
        wx, wy, wz = (float(v) for v in x[self._nq:self._nq + 3])
        v = x[self._nq + 3:self._nq + 6]
        output.SetFromVector([v[0] + wy * r[2] - wz * r[1], v[1] + wz * r[0] - wx * r[2],
                              v[2] + wx * r[1] - wy * r[0]])  # v_WB + w_WB x r

    def _Switched(self, context) -> bool:
        return self._then is not None and context.get_time() >= self._then[0]

    def _Offset(self, x):
        """R_WB p_BT (3 floats, m) at plant state x (plain floats: it runs twice a fast tick)."""
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rotation_from_quaternion(x[0:4]).tolist()
        p0, p1, p2 = self._p_BT_list
        return [r00 * p0 + r01 * p1 + r02 * p2, r10 * p0 + r11 * p1 + r12 * p2, r20 * p0 + r21 * p1 + r22 * p2]

    def _Point(self, context):
        if self._Switched(context):
            return self._then[1].copy()
        x = self._state.Eval(context)
        r = self._Offset(x)
        return np.array([x[4] + r[0], x[5] + r[1], x[6] + r[2]])
