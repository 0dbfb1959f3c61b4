"""Walking: gait schedules and footholds, the walking leg MPC (the contact schedule in its horizon),
the swing legs, the push-recovery step trigger and the walking arm's target. Imports the rooms
below it: `systems.multibody`, `systems.soil`, `systems.control`."""
