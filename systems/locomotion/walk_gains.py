"""The gain rule's walking part (systems/control/gain_rule.py gives its factors: s_f = m / m_paper
for forces, s_a = m_a / m_a,paper for the arm's; here also s_l = l / l_paper, the legs' lengths;
each is 1 for the paper robot, whose walk is its own settings, not scaled):
- the gait's period by sqrt(s_l): dynamic similarity, the same Froude number v^2 / (g l) at
  speeds in proportion to sqrt(l);
- the force bound per foot (WalkSettings.f_max), the swing foot's PD, its feedforward mass and its
  touchdown force by s_f; the gripper's impedance by s_a;
- lengths (the swing's height, the step's limit, the touchdown and lift-off heights) by s_l;
- the capture point's height is the robot's standing height; push recovery's trigger and settle
  offsets of the capture point by sqrt(h / h_paper), so that they stand for the same trunk
  velocities (0.11 and 0.04 m/s) on any robot.
"""

import dataclasses
import math

from locosoil.systems.control.gain_rule import GainFactors
from locosoil.models.robots.robot import PAPER_SCALES
from locosoil.systems.locomotion.gait_schedule import GAIT_TABLE


def ScaledWalkParts(gait, swing, impedance, f_max: float, scales: dict, stand_height: float) -> tuple:
    """(gait, swing, impedance, f_max) of a walk (systems.locomotion GaitParams and SwingParams,
    systems.control ArmImpedanceParams or None, N per foot) for a robot of `scales` standing at
    `stand_height` (m), by the rule of the module docstring."""
    k = GainFactors(scales)
    s_l = scales["leg_length"] / PAPER_SCALES["leg_length"]
    period = (gait.period or GAIT_TABLE[gait.gait][0]) * math.sqrt(s_l)  # s, dynamic similarity (Froude)
    gait = dataclasses.replace(gait, period=period, swing_height=gait.swing_height * s_l, max_step=gait.max_step * s_l)
    swing = dataclasses.replace(swing, kp=swing.kp * k["force"], kd=swing.kd * k["force"],
                                foot_mass=swing.foot_mass * k["force"], touchdown_force=swing.touchdown_force * k["force"],
                                touchdown_height=swing.touchdown_height * s_l, liftoff_height=swing.liftoff_height * s_l,
                                trunk_height=stand_height)
    if impedance is not None:
        impedance = dataclasses.replace(impedance, kp=impedance.kp * k["arm_force"], kd=impedance.kd * k["arm_force"])
    return gait, swing, impedance, f_max * k["force"]


def ScaledStepTrigger(trigger, stand_height: float, paper_stand_height: float):
    """StepTriggerParams (systems.locomotion.step_trigger) for a robot standing at `stand_height` (m),
    by the rule of the module docstring; None stays None."""
    if trigger is None:
        return None
    k = math.sqrt(stand_height / paper_stand_height)
    return dataclasses.replace(trigger, trunk_height=stand_height, trigger_distance=trigger.trigger_distance * k,
                               settle_distance=trigger.settle_distance * k)
