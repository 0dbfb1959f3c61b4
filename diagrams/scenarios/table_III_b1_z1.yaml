# The Table-III-style protocol of robot b1_z1: four soft terrains x three targets, one
# controller configuration for all (the gain rule's, systems/control/gain_rule.py). The targets are
# the paper's twelve moved into this arm's workspace: each one's offset from the paper robot's
# standing shoulder, scaled by the ratio of the arms' reaches, from this robot's standing shoulder
# (diagrams.experiments.table_iii.RobotSuiteTargets wrote this file; a test keeps the two equal).

gravel_1:
  robot: b1_z1
  terrain: gravel
  target: [0.8296, 0.0811, 0.8694]
  duration: 5

gravel_2:
  robot: b1_z1
  terrain: gravel
  target: [0.9017, -0.1295, 0.8841]
  duration: 5

gravel_3:
  robot: b1_z1
  terrain: gravel
  target: [0.8604, 0.0704, 0.8512]
  duration: 5

sand_1:
  robot: b1_z1
  terrain: sand
  target: [0.8672, 0.1015, 0.9007]
  duration: 5

sand_2:
  robot: b1_z1
  terrain: sand
  target: [0.9064, -0.0424, 0.8831]
  duration: 5

sand_3:
  robot: b1_z1
  terrain: sand
  target: [0.8383, -0.1587, 0.8836]
  duration: 5

compact_clay_1:
  robot: b1_z1
  terrain: compact_clay
  target: [0.8865, -0.1788, 0.7985]
  duration: 5

compact_clay_2:
  robot: b1_z1
  terrain: compact_clay
  target: [0.8308, 0.1274, 0.8789]
  duration: 5

compact_clay_3:
  robot: b1_z1
  terrain: compact_clay
  target: [0.8466, -0.0612, 0.8098]
  duration: 5

loose_clay_1:
  robot: b1_z1
  terrain: loose_clay
  target: [0.8688, -0.1844, 0.8060]
  duration: 5

loose_clay_2:
  robot: b1_z1
  terrain: loose_clay
  target: [0.8651, 0.0958, 0.8518]
  duration: 5

loose_clay_3:
  robot: b1_z1
  terrain: loose_clay
  target: [0.8905, -0.0879, 0.8431]
  duration: 5
