"""EndEffectorPosition: p_WE (m, world) of the gripper's end-effector point from the plant's
state, for the closed loop's `end_effector_position` output and its logger: the arm's forward
kinematics as a compiled serial chain from the trunk (systems/multibody/serial_arm.py, Drake's to
1e-15; from the plant's `body_poses`, the list of every body's pose crossed into Python at each
read, it cost 55 us a read in the reach's loop, measured).

Ports: input `state` (the plant's [q; v]); output `end_effector_position` (3, m, world).
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from locosoil.models.robots.robot import END_EFFECTOR, N_LEG_ACTUATORS, floating_body
from locosoil.systems.multibody.serial_arm import SerialArmChain, arm_kinematics


class EndEffectorPosition(LeafSystem):
    """Args: plant (finalized, the one whose state it reads)."""

    def __init__(self, plant):
        super().__init__()
        names = [plant.get_joint_actuator(a).joint().name() for a in plant.GetJointActuatorIndices()][N_LEG_ACTUATORS:]
        self._arm = SerialArmChain(plant, floating_body(plant), names, plant.GetFrameByName(END_EFFECTOR))
        self._nq = plant.num_positions()
        self._scratch = (np.zeros((3, 3)), np.zeros(3), np.zeros(6), np.zeros((6, len(names))))
        self._state = self.DeclareVectorInputPort("state", plant.num_positions() + plant.num_velocities())
        self.DeclareVectorOutputPort("end_effector_position", 3, self._Calc,
                                     prerequisites_of_calc={self._state.ticket()})
        self.PositionAt(plant.GetPositionsAndVelocities(plant.CreateDefaultContext()))  # the kernel loaded now

    def PositionAt(self, x) -> np.ndarray:
        """p_WE (3, m) at plant state x."""
        R_WE, p_WE, V_WE, J = self._scratch
        arm_kinematics(np.asarray(x, float), self._nq, *self._arm, R_WE, p_WE, V_WE, J)
        return p_WE.copy()

    def _Calc(self, context, output):
        output.SetFromVector(self.PositionAt(self._state.Eval(context)))
