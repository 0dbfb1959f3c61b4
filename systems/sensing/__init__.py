"""The robot's hardware between the plant and the controllers (the realistic preset): joint
encoders, the IMU, the trunk's EKF, the gripper camera and its servo, state noise, the actuator
model, the MPCs' compute latency and the ground's shape as perception gives it (`terrain_view`). Imports `locosoil.models` and `systems.multibody` only."""
