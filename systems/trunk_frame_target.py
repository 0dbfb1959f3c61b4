"""TrunkFrameTarget: a point fixed in the trunk frame, expressed in world: the arm's target while
the base walks (carry: the gripper held where it is relative to the trunk).

Ports: input `state` ([q; v]); output `target` (3, m, world) = p_WB + R_WB p_BT.
"""

import numpy as np
from pydrake.systems.framework import LeafSystem


class TrunkFrameTarget(LeafSystem):
    """Args: p_BT (3, m): the point in the trunk frame; nq: the plant's position count."""

    def __init__(self, p_BT, nq: int, nv: int):
        super().__init__()
        self._p_BT = np.asarray(p_BT, float)
        self._state = self.DeclareVectorInputPort("state", nq + nv)
        self.DeclareVectorOutputPort("target", 3, self._Calc)

    def _Calc(self, context, output):
        x = self._state.Eval(context)
        w, qx, qy, qz = x[0:4] / np.linalg.norm(x[0:4])
        R = np.array([[1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - w * qz), 2 * (qx * qz + w * qy)],
                      [2 * (qx * qy + w * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - w * qx)],
                      [2 * (qx * qz - w * qy), 2 * (qy * qz + w * qx), 1 - 2 * (qx * qx + qy * qy)]])
        output.SetFromVector(x[4:7] + R @ self._p_BT)
