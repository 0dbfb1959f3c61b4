"""The soil estimator's wiring: a SoilEstimator (systems.estimation.soil_estimator) between what
the robot senses and the leg MPC's `soil_estimate` input."""

from locosoil.systems.estimation.soil_estimator import SoilEstimator


def AddSoilEstimator(builder, plant, period: float, terrain, state, contact, torque, feedback=None, legs=None):
    """Adds the SoilEstimator named "soil_estimator" and connects its inputs.

    Args:
        plant: the controllers' plant (the robot as the robot believes it is).
        period: s, its sample period (the plant step).
        terrain: the ground's shape as the robot sees it (or None: flat).
        state: OutputPort of the state the controllers read (the sensors' under `realistic`).
        contact: OutputPort of the stance flags (the swing controller's touchdown detection).
        torque: OutputPort of the joint torques the joints get (the command, or the actuators'
            output as the robot's joint torque sensing reads it).
        feedback: the command's state feedback inside `torque` (SoilEstimator's), or None.
        legs: the legs (systems.multibody.serial_leg.RobotLegs, with the feet's radii), or None:
            the plant's point feet.
    Returns the SoilEstimator."""
    est = builder.AddNamedSystem("soil_estimator", SoilEstimator(plant, period, terrain, feedback=feedback,
                                                                      legs=legs))
    builder.Connect(state, est.GetInputPort("state"))
    builder.Connect(contact, est.GetInputPort("contact"))
    builder.Connect(torque, est.GetInputPort("actuation"))
    return est
