# The paper's Table III protocol (Wang, Adak, Fuentes): four soft terrains x three targets,
# one controller configuration for all. Targets are p_W (m) of the end effector, world frame.
# Load one with locosoil.diagrams.scenario.LoadScenario(filename, scenario_name), or run them all
# with `locosoil reproduce`. Every other field takes Scenario's default (0.5 ms step, implicit soil).

gravel_1:
  terrain: gravel
  target: [0.9741, 0.1648, 1.2028]
  duration: 5.0

gravel_2:
  terrain: gravel
  target: [1.1207, -0.2631, 1.2325]
  duration: 5.0

gravel_3:
  terrain: gravel
  target: [1.0368, 0.1430, 1.1658]
  duration: 5.0

sand_1:
  terrain: sand
  target: [1.0506, 0.2062, 1.2662]
  duration: 5.0

sand_2:
  terrain: sand
  target: [1.1301, -0.0862, 1.2305]
  duration: 5.0

sand_3:
  terrain: sand
  target: [0.9919, -0.3223, 1.2315]
  duration: 5.0

compact_clay_1:
  terrain: compact_clay
  target: [1.0897, -0.3631, 1.0586]
  duration: 5.0

compact_clay_2:
  terrain: compact_clay
  target: [0.9766, 0.2588, 1.2220]
  duration: 5.0

compact_clay_3:
  terrain: compact_clay
  target: [1.0086, -0.1244, 1.0817]
  duration: 5.0

loose_clay_1:
  terrain: loose_clay
  target: [1.0538, -0.3745, 1.0740]
  duration: 5.0

loose_clay_2:
  terrain: loose_clay
  target: [1.0462, 0.1945, 1.1670]
  duration: 5.0

loose_clay_3:
  terrain: loose_clay
  target: [1.0978, -0.1785, 1.1492]
  duration: 5.0
