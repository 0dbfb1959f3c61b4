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
  # except joint2 and joint3 (an override, issue 22): the SRDF's arm home folds the Z1 onto both
  # joints' limits (joint2 in [0, 2.97], joint3 in [-2.88, 0] rad), where the arm's task torques press
  # into the limits and a reach to a low target never leaves them (measured: 3 of B1 + Z1's 12 suite
  # cases stuck 0.4 m short). Raised off them to 0.8 / -0.5 rad: the gripper 0.32 m from the
  # shoulder (0.36 of the reach, as the paper robot's standing arm holds it).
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
  joint2: 0.8
  joint3: -0.5
  joint4: 0.0
  joint5: 0.0
  joint6: 0.0
  jointGripper: 0.0
