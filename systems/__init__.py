"""locosoil.systems: one LeafSystem or one pure model per module, no DiagramBuilder. Rooms, bottom
to top: `multibody` (kinematics, OSF), `scene` (push, force sum, truth outputs), `soil` (laws,
kernels, soil systems), `sensing` (encoders, IMU, EKF, camera, actuators), `control` (MPCs,
whole-body command), `locomotion` (gaits, walking MPC, swing legs); a room imports only rooms
below it. The contact-state accessors are here too: `from locosoil.systems import foot_force`.
"""

from locosoil.systems.soil.contact_state import contact_field, foot_force, foot_position, penetration

__all__ = ["contact_field", "foot_force", "foot_position", "penetration"]
