"""TrunkFrameTarget: a point fixed in the trunk frame, expressed in world: the arm's target while
the base walks (carry: the gripper held where it is relative to the trunk). Frozen, the point is
taken once, by an initialization event, with the trunk where it starts, and held in world (hold
while walking: the gripper should not move while the base walks).

Ports: input `state` ([q; v]); outputs `target` (3, m, world) = p_WB + R_WB p_BT and
`target_velocity` (3, m/s, world) = v_WB + w_WB x (R_WB p_BT) (zero when frozen).
State (frozen): the world point (discrete, set at initialization).
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from locosoil.systems.leg_kinematics import rotation_from_quaternion


class TrunkFrameTarget(LeafSystem):
    """Args: p_BT (3, m): the point in the trunk frame; nq: the plant's position count."""

    def __init__(self, p_BT, nq: int, nv: int, frozen: bool = False):
        super().__init__()
        self._p_BT = np.asarray(p_BT, float)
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
        x = self._state.Eval(context)
        r = self._Point(context) - x[4:7]  # R_WB p_BT
        w, v = x[self._nq:self._nq + 3], x[self._nq + 3:self._nq + 6]
        output.SetFromVector(v + np.cross(w, r))

    def _Point(self, context):
        x = self._state.Eval(context)
        return x[4:7] + rotation_from_quaternion(x[0:4]) @ self._p_BT
