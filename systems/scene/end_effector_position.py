"""EndEffectorPosition: p_WE (m, world) of the gripper's end-effector point from the plant's
body poses, for the closed loop's `end_effector_position` output and its logger.

Ports: input `body_poses` (the plant's, a list of RigidTransform by body index); output
`end_effector_position` (3, m, world).
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem

from locosoil.models.robots.robot import END_EFFECTOR


class EndEffectorPosition(LeafSystem):
    """Args: plant (finalized, the one whose body_poses it reads)."""

    def __init__(self, plant):
        super().__init__()
        frame = plant.GetFrameByName(END_EFFECTOR)
        self._body = int(frame.body().index())
        self._p_BE = frame.GetFixedPoseInBodyFrame().translation().copy()
        self._poses = self.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))
        self.DeclareVectorOutputPort("end_effector_position", 3, self._Calc,
                                     prerequisites_of_calc={self._poses.ticket()})

    def _Calc(self, context, output):
        X_WB = self._poses.Eval(context)[self._body]
        output.SetFromVector(X_WB.multiply(np.asarray(self._p_BE)))
