"""The robot's hardware between the plant and the controllers (the realistic preset): joint
encoders, the IMU, the trunk's EKF, the gripper camera and its servo, state noise, the actuator
model and the MPCs' compute latency. Imports `locosoil.models` and `systems.multibody` only."""
