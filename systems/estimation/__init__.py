"""What the robot learns online from its own senses, beside the trunk's state: each foot's ground
force from the joint torques and the model, and the soil under each foot (its normal law and its
friction, with variances, or bounds where the data cannot support a value). Imports
`locosoil.models`, `systems.multibody`, `systems.sensing` and `systems.soil`."""
