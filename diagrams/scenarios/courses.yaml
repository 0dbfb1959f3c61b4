# Named walking courses (issue 24): `locosoil walk --course NAME`, `locosoil walk-matrix --courses`.
# Fields: diagrams/scenario/courses.py (Course); the ground: diagrams/scenario/ground.py. The robot
# starts standing at the origin, heading +x, put down on the map at its static sinkage.

sand_slope:
  description: "a 10 deg sand slope from x = 0.6 m: trot 4 m up at 0.4 m/s, then 4 m back down, backwards"
  terrain: sand
  ground:
    height:
      slope: {grade_deg: 10.0, direction_deg: 0.0, start: [0.6, 0.0]}
  gait: trot
  legs:
    - {speed: 0.4, distance: 4.0}
    - {speed: -0.4, distance: 4.0}
  targets: {speed_error: 0.10, tilt_deg: 3.0, slip_per_stance: 0.03}

clay_steps:
  description: "5 cm steps on compact clay: two up (x = 1.0, 2.0 m), two down (x = 3.0, 4.0 m), trot at 0.3 m/s for 5 m"
  terrain: compact_clay
  ground:
    height:
      steps: [{x: 1.0, rise: 0.05}, {x: 2.0, rise: 0.05}, {x: 3.0, rise: -0.05}, {x: 4.0, rise: -0.05}]
  gait: trot
  legs:
    - {speed: 0.3, distance: 5.0}
  targets: {speed_error: 0.10, edge_strikes: 0}

rough_gravel:
  description: "rough gravel, 2 cm amplitude at 0.3 m wavelengths: trot at 0.5 m/s for 5 m"
  terrain: gravel
  ground:
    height:
      rough: {amplitude: 0.02, wavelength: 0.3, seed: 1}
  gait: trot
  legs:
    - {speed: 0.5, distance: 5.0}
  targets: {speed_error: 0.10}

transition:
  description: "sand -> loose clay -> gravel -> dry sand, 2 m each from x = 0.5 m: trot at 0.4 m/s for 8 m"
  terrain: sand
  ground:
    patches:
      - {soil: loose_clay, x: [2.5, 4.5], y: [-4.0, 4.0]}
      - {soil: gravel, x: [4.5, 6.5], y: [-4.0, 4.0]}
      - {soil: dry_sand, x: [6.5, 12.0], y: [-4.0, 4.0]}
  gait: trot
  legs:
    - {speed: 0.4, distance: 8.0}
  targets: {speed_error: 0.10}
