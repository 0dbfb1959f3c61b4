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
        r = self._Point(context) - x[4:7]  # R_WB p_BT
        w, v = x[self._nq:self._nq + 3], x[self._nq + 3:self._nq + 6]
        output.SetFromVector(v + np.cross(w, r))

    def _Switched(self, context) -> bool:
        return self._then is not None and context.get_time() >= self._then[0]

    def _Point(self, context):
        if self._Switched(context):
            return self._then[1].copy()
        x = self._state.Eval(context)
        return x[4:7] + rotation_from_quaternion(x[0:4]) @ self._p_BT
