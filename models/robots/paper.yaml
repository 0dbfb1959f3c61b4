# The paper's robot (Wang, Adak, Fuentes, Table II): a 24-DoF box-trunk quadruped with a
# PUMA-560-like arm. Its URDF is generated from RobotGeometry (models/robots/robot.py,
# `python -m locosoil.models.robots.robot`); this spec names its parts for the robot layer.
name: paper
description: "The paper's quadruped with a 6-DoF arm (Table II; box trunk, point feet)"
source: "locosoil: generated from RobotGeometry after Wang, Adak, Fuentes, Table II"
license: BSD-3-Clause
urdf:
  path: locosoil_robot.urdf
  packages:
    - {name: locosoil, path: .}
floating_body: trunk
legs:
  front_left: {joints: [front_left_hip_roll, front_left_hip_pitch, front_left_knee],
               foot: {body: front_left_shank, offset: [0.0, 0.0, -0.4], radius: 0.0}}
  front_right: {joints: [front_right_hip_roll, front_right_hip_pitch, front_right_knee],
                foot: {body: front_right_shank, offset: [0.0, 0.0, -0.4], radius: 0.0}}
  rear_left: {joints: [rear_left_hip_roll, rear_left_hip_pitch, rear_left_knee],
              foot: {body: rear_left_shank, offset: [0.0, 0.0, -0.4], radius: 0.0}}
  rear_right: {joints: [rear_right_hip_roll, rear_right_hip_pitch, rear_right_knee],
               foot: {body: rear_right_shank, offset: [0.0, 0.0, -0.4], radius: 0.0}}
arm:
  joints: [arm_base_yaw, arm_shoulder_pitch, arm_elbow, arm_wrist_roll, arm_wrist_pitch, arm_wrist_yaw]
  locked: []
  end_effector: {body: arm_gripper, offset: [0.0, 0.0, 0.0]}  # the wrist centre (the PUMA's position task)
standing:  # RobotGeometry.standing_positions(): each foot right below its hip, the arm folded forward
  front_left_hip_roll: 0.0
  front_left_hip_pitch: 0.6
  front_left_knee: -1.2
  front_right_hip_roll: 0.0
  front_right_hip_pitch: 0.6
  front_right_knee: -1.2
  rear_left_hip_roll: 0.0
  rear_left_hip_pitch: 0.6
  rear_left_knee: -1.2
  rear_right_hip_roll: 0.0
  rear_right_hip_pitch: 0.6
  rear_right_knee: -1.2
  arm_base_yaw: 0.0
  arm_shoulder_pitch: 0.0
  arm_elbow: 2.4
  arm_wrist_roll: 0.0
  arm_wrist_pitch: 0.0
  arm_wrist_yaw: 0.0
