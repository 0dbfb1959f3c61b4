"""What a run achieved, as pure functions of its logs: the reach metrics (tilt, sinkage, slip,
settle time) and the walking metrics (speed, heading, slip per stance, touchdown timing).
Imports `locosoil.models` and `locosoil.systems` (the contact_state layout)."""
