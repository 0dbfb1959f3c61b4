# The Table-III-style protocol of robot go2_z1: four soft terrains x three targets, one
# controller configuration for all (the gain rule's, systems/control/gain_rule.py). The targets are
# the paper's twelve moved into this arm's workspace: each one's offset from the paper robot's
# standing shoulder, scaled by the ratio of the arms' reaches, from this robot's standing shoulder
# (diagrams.experiments.table_iii.RobotSuiteTargets wrote this file; a test keeps the two equal).

gravel_1:
  robot: go2_z1
  terrain: gravel
  target: [0.5796, 0.0811, 0.6771]
  duration: 5

gravel_2:
  robot: go2_z1
  terrain: gravel
  target: [0.6517, -0.1295, 0.6917]
  duration: 5

gravel_3:
  robot: go2_z1
  terrain: gravel
  target: [0.6104, 0.0704, 0.6589]
  duration: 5

sand_1:
  robot: go2_z1
  terrain: sand
  target: [0.6172, 0.1015, 0.7083]
  duration: 5

sand_2:
  robot: go2_z1
  terrain: sand
  target: [0.6564, -0.0424, 0.6908]
  duration: 5

sand_3:
  robot: go2_z1
  terrain: sand
  target: [0.5883, -0.1587, 0.6912]
  duration: 5

compact_clay_1:
  robot: go2_z1
  terrain: compact_clay
  target: [0.6365, -0.1788, 0.6061]
  duration: 5

compact_clay_2:
  robot: go2_z1
  terrain: compact_clay
  target: [0.5808, 0.1274, 0.6866]
  duration: 5

compact_clay_3:
  robot: go2_z1
  terrain: compact_clay
  target: [0.5966, -0.0612, 0.6175]
  duration: 5

loose_clay_1:
  robot: go2_z1
  terrain: loose_clay
  target: [0.6188, -0.1844, 0.6137]
  duration: 5

loose_clay_2:
  robot: go2_z1
  terrain: loose_clay
  target: [0.6151, 0.0958, 0.6595]
  duration: 5

loose_clay_3:
  robot: go2_z1
  terrain: loose_clay
  target: [0.6405, -0.0879, 0.6507]
  duration: 5
