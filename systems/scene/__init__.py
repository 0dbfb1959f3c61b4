"""What acts on the plant from outside the robot, or reads its truth for the logs: a push on the
trunk, the sum of the spatial-force inputs, the gripper's true position. Imports
`locosoil.models` and `systems.multibody` (the arm's compiled kinematics) only."""
