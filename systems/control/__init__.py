"""The controllers of one stance: the MPC core on MathematicalProgram, the leg-force and arm-motion
MPCs (the leg MPC's model in `leg_model`, the condensed prediction in `condensed_model`), their QP solved by daqp from the program's own QP (`dense_qp`), the whole-body command, the
joint PD baseline and the arm impedance. Imports
`locosoil.models`, `systems.multibody` and `systems.soil` (the MPC's soil model)."""
