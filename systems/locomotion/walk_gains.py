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
And what each gait asks of the leg MPC on any robot: its moves (CONTROL_HORIZON) and, for the
pace, a heavier rate weight and a capped friction pyramid (GAIT_LEG_MPC, GaitLegParams); and what
walking asks of the arm MPC (WALKING_ARM_MPC, WalkingArmParams).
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


# Moves of the walking leg MPC per gait, its prediction being the paper's 10 x 0.02 s = 0.2 s (a
# trot's or pace's whole stance). Trot and pace put the contact schedule in every move (10): with
# the paper's 3 the pace fell on sand. The statically stable walk keeps the paper's 3, its slow
# stance changes fitting the 3 moves. (Before the soil's damper branch was taken at the end of the
# step, the walk fell on sand after 6 s with 10 moves and after 9 s with 3; since, measured over
# 5 m at 0.15 m/s on sand, both hold: 5.000 m travelled, no fall. The walk matrix and the walking
# goldens run the walk with 3.)
CONTROL_HORIZON = {"trot": 10, "pace": 10, "walk": 3, "stand": 3}


# What a gait asks of the leg MPC beyond the walk's params: the input-rate weight's factor and
# the friction pyramid's cap. The pace (measured on dry sand and clayey soil, 0.3 m/s for 5 m):
# with its stance drawn in (gait_schedule.STANCE_WIDTH) alone it fell on dry sand at 1.75 s with
# eq. 11's rate weight, whose first moves swing hundreds of newtons from one tick to the next on
# a plastic soil (a stiff unloading under a soft loading curve); 30x holds it (on Table I sand
# the pace's trunk height rms goes from 3.0 to 4.6 mm). A pyramid above the soil's traction let
# the first stances' feet skid 0.15-0.44 m on clayey soil (0.27-0.31) before any foot had slid
# for the estimate to see it (0.6: fell at 1.25 s; 0.3: at 8.75 s): the pace's half-width stance
# asks ~0.2, so its pyramid starts, and stays, at 0.25 at most.
#
# The pace also keeps the swing feet out of the model's trunk response (`next_stance`: False;
# walking_leg_mpc._ModelResponse): with the next pair's columns in the model, its first stances on
# dry sand tilted 5.8 deg against 3.1 (height rms 5.6 against 14.7 mm; its rate factor 10 or 100,
# a pyramid of 0.2 or 0.3: 5.1-5.9 deg), B1 + Z1's pace on sand 2.45 against 2.21 deg and Go2 + Z1's
# 2.41 against 3.30 deg (3 m each): no gain that holds on every soil and robot, where the trot's is
# one (its hop gone; the clayey trot at 0.5 m/s, which fell at 3.75 s, holds).
GAIT_LEG_MPC = {"pace": {"r_rate_factor": 30.0, "friction_cap": 0.25, "next_stance": False}}


def GaitModelsNextStance(gait: str) -> bool:
    """Whether the walking MPC's model gives a swing foot the response of its next stance
    (WalkingLegMpc's `next_stance`, by GAIT_LEG_MPC; True where a gait does not say)."""
    return bool(GAIT_LEG_MPC.get(gait, {}).get("next_stance", True))


def GaitLegParams(leg, gait: str):
    """The leg MPC's params (systems.control LegForceMpcParams) for `gait` by GAIT_LEG_MPC: the
    rate weight times the gait's factor (on whatever a robot's gain rule made it), the pyramid's
    coefficient no more than its cap; other gaits as given."""
    need = GAIT_LEG_MPC.get(gait)
    if need is None:
        return leg
    return dataclasses.replace(leg, r_rate=leg.r_rate * need["r_rate_factor"],
                               friction=min(leg.friction, need["friction_cap"]))


# What walking asks of the arm MPC on any robot while it holds its gripper in world (a hold; in the
# trunk frame, a carry or any walk, and in a fetch's reach after its stop it keeps the reach's): its
# disturbance observer at a third of the reach's gain. Walking, the arm's disturbance is the trunk's motion under it, and the base that the arm
# pushes against is itself moving: at the reach's 0.3 of the innovation a tick, the Go2 + Z1 holding
# its gripper in world (the 4.7 kg arm a fifth of the robot) rocked in roll at 6.5 Hz, 5.5 deg peak
# to peak, from 1.75 s of its 0.3 m walk to the end (gripper 8.9 mm off); at 0.1 it holds 3.3 mm and
# 1.1 deg, at 0.15 6.9 mm, 0.2 6.5 mm (measured on sand with the walking MPC's full-horizon model,
# walking_leg_mpc._ModelResponse). The paper robot's hold 2.1 mm (2.1 at 0.3), B1 + Z1's 2.0 mm
# (2.5). In the trunk frame it is not taken: the Go2 + Z1's pace on sand (the arm carried) tilted
# 3.30 deg with it against 2.90 without.
WALKING_ARM_MPC = {"observer_gain_factor": 1.0 / 3.0}


def WalkingArmParams(arm):
    """The arm MPC's params (systems.control ArmMotionMpcParams) in the walking loop by
    WALKING_ARM_MPC: the observer's gain times its factor, on whatever the scenario set."""
    return dataclasses.replace(arm, observer_gain=arm.observer_gain * WALKING_ARM_MPC["observer_gain_factor"])
