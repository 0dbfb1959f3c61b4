"""The robot's hardware between the plant and the controllers (the realistic preset): joint
encoders, the IMU, the trunk's EKF, the gripper camera and its servo, state noise and the actuator
model. Imports `locosoil.models` and `systems.multibody` only."""
