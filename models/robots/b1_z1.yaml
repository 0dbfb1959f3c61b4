# Unitree B1 with the Unitree Z1 arm, one URDF (example-robot-data's b1_description/urdf/b1-z1.urdf,
# installed from PyPI by the `robots` extra, not copied here). The Z1 is welded to the trunk by the
# URDF itself (z1_static_joint: 0.35 m ahead of the trunk's centre, 0.09 m up).
name: b1_z1
description: "Unitree B1 quadruped with the Unitree Z1 arm (one URDF)"
source: "example-robot-data (PyPI) b1_description/urdf/b1-z1.urdf; upstream unitreerobotics/unitree_ros"
license: "MPL-2.0 (the model, per its README); example-robot-data BSD-3-Clause"
urdf:
  distribution: example-robot-data
  path: cmeel.prefix/share/example-robot-data/robots/b1_description/urdf/b1-z1.urdf
  packages:
    - {name: example-robot-data, path: cmeel.prefix/share/example-robot-data}
    - {name: b1_description, path: cmeel.prefix/share/example-robot-data/robots/b1_description}
floating_body: base  # the URDF's root: a massless link welded to the trunk
legs:  # foot radius: the URDF's collision sphere on each *_foot link (0.04 m)
  front_left: {joints: [FL_hip_joint, FL_thigh_joint, FL_calf_joint], foot: {body: FL_foot, radius: 0.04}}
  front_right: {joints: [FR_hip_joint, FR_thigh_joint, FR_calf_joint], foot: {body: FR_foot, radius: 0.04}}
  rear_left: {joints: [RL_hip_joint, RL_thigh_joint, RL_calf_joint], foot: {body: RL_foot, radius: 0.04}}
  rear_right: {joints: [RR_hip_joint, RR_thigh_joint, RR_calf_joint], foot: {body: RR_foot, radius: 0.04}}
arm:
  joints: [joint1, joint2, joint3, joint4, joint5, joint6]
  locked: [jointGripper]  # the gripper's jaw, held closed
  # Between the jaws: 0.1 m ahead of the gripper stator's origin along its x axis (chosen; the
  # URDF names no grasp frame).
  end_effector: {body: gripperStator, offset: [0.1, 0.0, 0.0]}
standing:  # the SRDF's "standing_with_arm_home" (b1_description/srdf/b1-z1.srdf)
  FL_hip_joint: 0.0
  FL_thigh_joint: 0.8
  FL_calf_joint: -1.6
  FR_hip_joint: 0.0
  FR_thigh_joint: 0.8
  FR_calf_joint: -1.6
  RL_hip_joint: 0.0
  RL_thigh_joint: 0.8
  RL_calf_joint: -1.6
  RR_hip_joint: 0.0
  RR_thigh_joint: 0.8
  RR_calf_joint: -1.6
  joint1: 0.0
  joint2: 0.0
  joint3: 0.0
  joint4: 0.0
  joint5: 0.0
  joint6: 0.0
  jointGripper: 0.0
