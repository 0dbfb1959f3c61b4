"""Gains that follow the robot (issue 22): the reach loop's controller settings for any robot, from
its sizes, by one rule. The paper robot gets its own settings back exactly (every factor is 1).

The sizes are models.robots.loader.RobotScales's: total mass m (kg), leg length l (m, hip to foot,
straight), the arm's mass m_a (kg, outboard of its first joint) and its reach r_a (m); the
paper's are models.robots.robot.PAPER_SCALES (75 kg, 0.8 m, 5 kg, 1.8 m).
- Forces scale with the weight they carry: the leg MPC's force bounds (f_min, f_max) by
  s_f = m / m_paper, the arm MPC's force bound by s_a = m_a / m_a,paper.
- The MPCs' costs keep the paper's trade-off between the state's error and the forces that
  remove it: a force n times larger costs the same, so each force weight (r_rate, r_reference)
  is divided by its scale squared; the state weights and the horizon are the paper's. (Scaling
  the state weights as well, by Froude similarity (position by 1 / s_l^2, velocity by 1 / s_l,
  angular velocity by s_l, s_l = l / l_paper), was measured on a 2 m Go2 + Z1 trot on sand:
  trunk height rms 14.9 mm and tilt 3.02 deg against 19.7 mm and 2.10 deg with them kept; kept.)
- Joint damping and the wrist's PD follow the load the joint holds, as the stand's PD gains do
  (joint_pd_controller.RobotPdGains): legs by m l / (m l)_paper, the arm and the wrist by
  m_a r_a / (m_a r_a)_paper.
- Walking: systems/locomotion/walk_gains.py, by the same factors.
The soil's limits (the sinkage bound, the friction pyramid, the planned touchdown depth) belong to
the soil, not the robot, and stay.
"""

import dataclasses

from locosoil.models.robots.robot import PAPER_SCALES


def GainFactors(scales: dict) -> dict:
    """The rule's factors for a robot of `scales` (RobotScales): force (legs), arm force, leg
    load and arm load, each 1 for the paper robot."""
    p = PAPER_SCALES
    return {"force": scales["mass"] / p["mass"], "arm_force": scales["arm_mass"] / p["arm_mass"],
            "leg_load": (scales["mass"] * scales["leg_length"]) / (p["mass"] * p["leg_length"]),
            "arm_load": (scales["arm_mass"] * scales["arm_reach"]) / (p["arm_mass"] * p["arm_reach"])}


def ScaledControllerConfig(config, scales: dict):
    """A copy of `config` (diagrams.scenario.schema.ControllerConfig: its leg, arm and command
    settings) with the rule of the module docstring applied for a robot of `scales`."""
    k = GainFactors(scales)
    leg, arm, cmd = config.leg, config.arm, config.command
    leg = dataclasses.replace(leg, f_min=leg.f_min * k["force"], f_max=leg.f_max * k["force"],
                              r_rate=leg.r_rate / k["force"] ** 2, r_reference=leg.r_reference / k["force"] ** 2,
)
    arm = dataclasses.replace(arm, f_max=arm.f_max * k["arm_force"], r_rate=arm.r_rate / k["arm_force"] ** 2)
    cmd = dataclasses.replace(cmd, leg_damping=cmd.leg_damping * k["leg_load"],
                              arm_damping=cmd.arm_damping * k["arm_load"], wrist_kp=cmd.wrist_kp * k["arm_load"],
                              wrist_kd=cmd.wrist_kd * k["arm_load"])
    return dataclasses.replace(config, leg=leg, arm=arm, command=cmd)

