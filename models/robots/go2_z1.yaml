# Unitree Go2 with a Unitree Z1 arm mounted on its trunk: two URDFs of example-robot-data (installed
# from PyPI by the `robots` extra, not copied here), welded at a mount chosen here.
name: go2_z1
description: "Unitree Go2 quadruped with a Unitree Z1 arm on its trunk (two URDFs, mount chosen here)"
source: "example-robot-data (PyPI) go2_description/urdf/go2.urdf + z1_description/urdf/z1.urdf; upstream unitreerobotics/unitree_ros"
license: "MPL-2.0 (the models, per their READMEs); example-robot-data BSD-3-Clause"
urdf:
  distribution: example-robot-data
  path: cmeel.prefix/share/example-robot-data/robots/go2_description/urdf/go2.urdf
  packages:
    - {name: example-robot-data, path: cmeel.prefix/share/example-robot-data}
arm_urdf:
  distribution: example-robot-data
  path: cmeel.prefix/share/example-robot-data/robots/z1_description/urdf/z1.urdf
  packages:
    - {name: example-robot-data, path: cmeel.prefix/share/example-robot-data}
# The Z1's base on the Go2's back (chosen): on the trunk's centre line, 0.1 m ahead of the base
# frame (the arm's weight over the front half, as B1 + Z1 carries it 0.35 m ahead on a longer
# trunk), 0.09 m up: the top of the trunk's collision hull (base_convex.stl reaches z = 0.089 m).
mount: {parent: base, child: link00, xyz: [0.1, 0.0, 0.09], rpy: [0.0, 0.0, 0.0]}
floating_body: base
legs:  # foot radius: the foot's collision mesh (foot_convex.stl) reaches 0.023 m below the foot link's origin
  front_left: {joints: [FL_hip_joint, FL_thigh_joint, FL_calf_joint], foot: {body: FL_foot, radius: 0.023}}
  front_right: {joints: [FR_hip_joint, FR_thigh_joint, FR_calf_joint], foot: {body: FR_foot, radius: 0.023}}
  rear_left: {joints: [RL_hip_joint, RL_thigh_joint, RL_calf_joint], foot: {body: RL_foot, radius: 0.023}}
  rear_right: {joints: [RR_hip_joint, RR_thigh_joint, RR_calf_joint], foot: {body: RR_foot, radius: 0.023}}
arm:
  joints: [joint1, joint2, joint3, joint4, joint5, joint6]
  locked: [jointGripper]
  end_effector: {body: gripperStator, offset: [0.1, 0.0, 0.0]}  # between the jaws (chosen, as for b1_z1)
standing:  # legs: the SRDF's "standing" (go2_description/srdf/go2.srdf); arm: the Z1 SRDF's "home"
  # except joint2 and joint3 (an override, issue 22): the SRDF's arm home folds the Z1 onto both
  # joints' limits (joint2 in [0, 2.97], joint3 in [-2.88, 0] rad), where the arm's task torques press
  # into the limits and a reach to a low target never leaves them (measured with this Z1 on the B1:
  # 3 of its 12 suite cases stuck 0.4 m short; on the Go2 the same 3). Raised off them to 0.8 / -0.5
  # rad: the gripper 0.32 m from the shoulder (0.36 of the reach, as the paper robot's arm stands).
  FL_hip_joint: 0.068
  FL_thigh_joint: 0.785
  FL_calf_joint: -1.44
  FR_hip_joint: -0.068
  FR_thigh_joint: 0.785
  FR_calf_joint: -1.44
  RL_hip_joint: 0.068
  RL_thigh_joint: 0.785
  RL_calf_joint: -1.44
  RR_hip_joint: -0.068
  RR_thigh_joint: 0.785
  RR_calf_joint: -1.44
  joint1: 0.0
  joint2: 0.8
  joint3: -0.5
  joint4: 0.0
  joint5: 0.0
  joint6: 0.0
  jointGripper: 0.0
actuators:  # go2.urdf has no transmissions: one actuator per leg joint
  source: "go2.urdf has no transmission tags; the Go2's 12 leg motors"
  joints: [FL_hip_joint, FL_thigh_joint, FL_calf_joint, FR_hip_joint, FR_thigh_joint, FR_calf_joint,
           RL_hip_joint, RL_thigh_joint, RL_calf_joint, RR_hip_joint, RR_thigh_joint, RR_calf_joint]
effort_limits:  # go2.urdf's <limit effort>, given here because Drake takes an added actuator's limit from its call
  source: "go2.urdf <limit effort>: 23.7 (hip, thigh), 45.43 (calf) N m"
  values: {FL_hip_joint: 23.7, FL_thigh_joint: 23.7, FL_calf_joint: 45.43, FR_hip_joint: 23.7, FR_thigh_joint: 23.7,
           FR_calf_joint: 45.43, RL_hip_joint: 23.7, RL_thigh_joint: 23.7, RL_calf_joint: 45.43, RR_hip_joint: 23.7,
           RR_thigh_joint: 23.7, RR_calf_joint: 45.43}
gain_overrides:  # an override beyond the gain rule (issue 22), measured on sand
  reason: >-
    The rule scales the walking loop's gripper impedance by the arm's mass, but the 4.7 kg Z1 is a
    fifth of this 21 kg robot (the paper's arm a fifteenth): at the rule's gains the impedance shook
    the trunk (trot at 0.4 m/s on the four soft soils: height rms 20-24 mm, tilt 2.6-5.5 deg) and a
    0.6 m/s push in none of 8 directions came to rest; at 0.1 of them 7 mm, 1.1-1.2 deg, and 8 of 8
    at rest within 1.21 s (0.05 and 0.2 the same; 0.3: 2 of 8). The carry's gripper (trunk frame)
    moves 16.6 mm against 3.8.
  arm_impedance: 0.1
