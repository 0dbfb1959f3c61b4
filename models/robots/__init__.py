"""Robots: the paper's robot (Table II) generated as a URDF, its names and geometry, and the
function that adds it to a plant (`robot`); the robot spec, one YAML file per robot (`spec`:
`paper`, `b1_z1`, `go2_z1`) and its loading into a plant, checked against the URDF (`loader`).
Imports nothing of locosoil but `models.errors` and `models.yaml_files`."""
