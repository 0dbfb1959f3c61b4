"""The paper's 24-DoF quadruped with a PUMA-560-like arm (Section II-A, Fig. 2, Table II).

The URDF `locosoil_robot.urdf` beside this module is generated from `RobotGeometry` by
`MakeRobotUrdf` (a test keeps the two identical; regenerate with
`python -m locosoil.models.robots.robot`). `AddRobot` adds it to a MultibodyPlant and makes the
standing pose the plant's default.

Choices where the paper is silent (all in `RobotGeometry`):
- World origin: on the undeformed ground (z = 0), below the trunk's centre in the standing pose;
  x forward, z up. The ground is the plane z = 0.
- Trunk frame B at the box's centre; box 1.0 (x) x 0.6 (y) x 0.15 (z) m, 50 kg.
- Hips at the four corners of the trunk's bottom face, p_BH = (+-0.4, +-0.3, -0.075) m.
- Leg chain: hip_roll (about x) -> massless hip link -> hip_pitch (about y) -> thigh (0.4 m, 3 kg)
  -> knee (about y) -> shank (0.4 m, 2 kg) -> point foot at the shank's tip. 4 x 5 kg = 20 kg.
- Arm at the centre of the trunk's top face, p_BA = (0, 0, 0.075) m: base_yaw (about z) ->
  massless link -> shoulder_pitch (about y) -> upper arm (0.9 m, 2.5 kg) -> elbow (about y) ->
  forearm (0.9 m, 2.0 kg) -> spherical wrist: wrist_roll (z), wrist_pitch (y), wrist_yaw (x),
  three axes through the forearm's tip -> gripper (0.1 m cube, 0.5 kg, centred on the wrist
  centre). 2.5 + 2.0 + 0.5 = 5 kg. The end-effector frame is the wrist centre, as for the PUMA
  560's position task: the wrist's angles then orient the gripper without moving the end effector.
- Standing pose: hip_pitch = 0.6 rad, knee = -1.2 rad (the foot right below its hip), trunk centre
  0.075 + 0.8 cos(0.6) = 0.7353 m above the feet; arm folded forward (shoulder 0, elbow 2.4 rad),
  end effector at (0.608, 0, 1.046) m.
- Limits (what a robot of this size would have): hip_roll +-0.6 rad, hip_pitch +-1.6 rad,
  knee [-2.7, 0.1] rad, 200/200/300 N m; arm base_yaw +-pi, shoulder_pitch +-2.0, elbow +-2.8,
  wrist +-pi rad, 150/200/150/20/20/20 N m; 20 rad/s (legs) and 10 rad/s (arm).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

MODELS_DIR = Path(__file__).resolve().parent
URDF_PATH = MODELS_DIR / "locosoil_robot.urdf"
PACKAGE_XML = MODELS_DIR / "package.xml"

# Legs and joints by name; this order is the actuation order of the plant (legs then arm).
LEG_NAMES = ("front_left", "front_right", "rear_left", "rear_right")
LEG_JOINTS = ("hip_roll", "hip_pitch", "knee")
ARM_JOINTS = ("base_yaw", "shoulder_pitch", "elbow", "wrist_roll", "wrist_pitch", "wrist_yaw")
TRUNK = "trunk"
END_EFFECTOR = "end_effector"


def leg_joint_name(leg: str, joint: str) -> str:
    """The URDF name of a leg joint, e.g. `front_left_knee`."""
    return f"{leg}_{joint}"


def arm_joint_name(joint: str) -> str:
    """The URDF name of an arm joint, e.g. `arm_elbow`."""
    return f"arm_{joint}"


def foot_frame_name(leg: str) -> str:
    return f"{leg}_foot"


def shank_body_name(leg: str) -> str:
    return f"{leg}_shank"


ACTUATED_JOINTS = tuple(leg_joint_name(l, j) for l in LEG_NAMES for j in LEG_JOINTS) + tuple(
    arm_joint_name(j) for j in ARM_JOINTS
)


@dataclasses.dataclass(frozen=True)
class RobotGeometry:
    """Dimensions (m), masses (kg) and limits of the robot. Table II unless marked `choice`."""

    trunk_size: tuple = (1.0, 0.6, 0.15)  # m, x (length), y (width), z (height)
    trunk_mass: float = 50.0  # kg
    trunk_com: tuple = (0.0, 0.0, 0.0)  # m, the trunk's centre of mass in its frame (a model error moves it)
    thigh_size: tuple = (0.06, 0.1, 0.4)  # m, x (height), y (width), z (length along the link)
    shank_size: tuple = (0.06, 0.1, 0.4)  # m, as the thigh
    thigh_mass: float = 3.0  # kg, choice: 3 + 2 kg a leg, 20 kg for four
    shank_mass: float = 2.0  # kg, choice
    hip_offset: tuple = (0.4, 0.3, -0.075)  # m, choice: |p_BH| of the hips in the trunk frame
    arm_link_size: tuple = (0.06, 0.1, 0.9)  # m, x (height), y (width), z (length)
    upper_arm_mass: float = 2.5  # kg, choice: 2.5 + 2.0 + 0.5 = 5 kg
    forearm_mass: float = 2.0  # kg, choice
    gripper_size: float = 0.1  # m, choice: a cube centred on the wrist centre
    gripper_mass: float = 0.5  # kg, choice
    arm_mount: tuple = (0.0, 0.0, 0.075)  # m, p_BA: centre of the trunk's top face
    stand_hip_pitch: float = 0.6  # rad, choice
    stand_knee: float = -1.2  # rad, choice: -2 x hip_pitch puts the foot under the hip
    stand_arm: tuple = (0.0, 0.0, 2.4, 0.0, 0.0, 0.0)  # rad, ARM_JOINTS order, choice
    leg_effort: tuple = (200.0, 200.0, 300.0)  # N m, LEG_JOINTS order
    arm_effort: tuple = (150.0, 200.0, 150.0, 20.0, 20.0, 20.0)  # N m, ARM_JOINTS order
    leg_limits: tuple = ((-0.6, 0.6), (-1.6, 1.6), (-2.7, 0.1))  # rad
    arm_limits: tuple = (
        (-math.pi, math.pi),
        (-2.0, 2.0),
        (-2.8, 2.8),
        (-math.pi, math.pi),
        (-math.pi, math.pi),
        (-math.pi, math.pi),
    )  # rad
    leg_velocity_limit: float = 20.0  # rad/s
    arm_velocity_limit: float = 10.0  # rad/s

    @property
    def leg_length(self) -> float:
        return self.thigh_size[2] + self.shank_size[2]

    @property
    def arm_reach(self) -> float:
        """Largest distance from the shoulder to the wrist centre (m): the arm stretched."""
        return 2.0 * self.arm_link_size[2]

    @property
    def stand_height(self) -> float:
        """Height of the trunk's centre above the feet in the standing pose (m)."""
        l1, l2 = self.thigh_size[2], self.shank_size[2]
        a = self.stand_hip_pitch
        return -self.hip_offset[2] + l1 * math.cos(a) + l2 * math.cos(a + self.stand_knee)

    @property
    def total_mass(self) -> float:
        return (
            self.trunk_mass
            + 4 * (self.thigh_mass + self.shank_mass)
            + self.upper_arm_mass
            + self.forearm_mass
            + self.gripper_mass
        )

    def hip_position(self, leg: str) -> tuple:
        """p_BH (m) of a leg's hip in the trunk frame."""
        sx = 1.0 if leg.startswith("front") else -1.0
        sy = 1.0 if leg.endswith("left") else -1.0
        return (sx * self.hip_offset[0], sy * self.hip_offset[1], self.hip_offset[2])

    def standing_positions(self) -> dict:
        """Joint name -> angle (rad) in the standing pose."""
        q = {}
        for leg in LEG_NAMES:
            q[leg_joint_name(leg, "hip_roll")] = 0.0
            q[leg_joint_name(leg, "hip_pitch")] = self.stand_hip_pitch
            q[leg_joint_name(leg, "knee")] = self.stand_knee
        for joint, angle in zip(ARM_JOINTS, self.stand_arm):
            q[arm_joint_name(joint)] = angle
        return q

    def shoulder_position_standing(self) -> np.ndarray:
        """p_WS (m) of the shoulder (arm base) in the standing pose, undeformed ground."""
        return np.array([self.arm_mount[0], self.arm_mount[1], self.stand_height + self.arm_mount[2]])


def ArmInverseKinematics(p_WT, geometry: RobotGeometry = RobotGeometry(), p_WS=None) -> tuple:
    """(base_yaw, shoulder_pitch, elbow) (rad) that put the wrist centre at p_WT (m), the trunk
    level with its shoulder at p_WS (default: the standing pose's), elbow bent forward (> 0).

    Raises ValueError when p_WT is beyond the stretched arm.
    """
    S = geometry.shoulder_position_standing() if p_WS is None else np.asarray(p_WS, float)
    d = np.asarray(p_WT, float) - S
    L = geometry.arm_link_size[2]
    r, z = math.hypot(d[0], d[1]), d[2]
    c = (r * r + z * z - 2 * L * L) / (2 * L * L)
    if not -1.0 <= c <= 1.0:
        raise ValueError(f"target {list(p_WT)} is beyond the arm's reach of {2 * L} m")
    elbow = math.acos(c)
    shoulder = math.atan2(r, z) - math.atan2(L * math.sin(elbow), L + L * math.cos(elbow))
    return math.atan2(d[1], d[0]), shoulder, elbow


def PerturbedGeometry(seed: int, mass: float, com: float, length: float,
                      g: RobotGeometry = RobotGeometry()) -> RobotGeometry:
    """A model error: `g` with every link's mass x (1 + U(-mass, mass)), the trunk's centre of
    mass moved by U(-com, com) (m) per axis, and the thigh's, shank's and arm links' lengths x
    (1 + U(-length, length)) (the four legs alike; the inertias follow the boxes). Drawn from a
    generator seeded by `seed`; all zero gives `g`."""
    rng = np.random.default_rng([int(seed), 0x90DE1])
    m = [float(x) for x in 1.0 + mass * rng.uniform(-1.0, 1.0, 6)]
    c = com * rng.uniform(-1.0, 1.0, 3)
    s = [float(x) for x in 1.0 + length * rng.uniform(-1.0, 1.0, 3)]

    def longer(size, k):
        return (size[0], size[1], float(size[2] * k))

    return dataclasses.replace(
        g, trunk_mass=g.trunk_mass * m[0], thigh_mass=g.thigh_mass * m[1], shank_mass=g.shank_mass * m[2],
        upper_arm_mass=g.upper_arm_mass * m[3], forearm_mass=g.forearm_mass * m[4], gripper_mass=g.gripper_mass * m[5],
        trunk_com=tuple(float(x) for x in np.asarray(g.trunk_com) + c),
        thigh_size=longer(g.thigh_size, s[0]), shank_size=longer(g.shank_size, s[1]),
        arm_link_size=longer(g.arm_link_size, s[2]))


def actuated_joint_indices(plant):
    """(position indices, velocity indices) of the actuated joints, in actuation order: the legs
    (LEG_NAMES, each from the trunk out: ACTUATED_JOINTS for this robot) then the arm, base to wrist,
    which is also the order models.robots.loader gives any robot spec's plant."""
    joints = [plant.get_joint_actuator(a).joint() for a in plant.GetJointActuatorIndices()]
    return np.array([j.position_start() for j in joints]), np.array([j.velocity_start() for j in joints])


N_LEG_ACTUATORS = 12  # 4 legs x 3 joints: the first actuators; the arm's follow
N_ARM_POSITION = 3  # the arm's first three joints place the end effector (the paper's base, shoulder, elbow)
N_ARM_WRIST = 3  # its last three orient the gripper (the paper's spherical wrist; a Z1's joints 4-6)
# The paper robot's sizes, which the gain rule scales from (systems/control/gain_rule.py): total
# mass (kg), leg length (m, hip to foot, straight), the arm's mass (kg, outboard of its first
# joint) and reach (m); Table II, as models.robots.loader.RobotScales measures any robot's.
PAPER_SCALES = {"mass": 75.0, "leg_length": 0.8, "arm_mass": 5.0, "arm_reach": 1.8}


def leg_velocity_indices(plant) -> np.ndarray:
    """v indices (12) of the leg joints, LEG_NAMES order, each leg's from the trunk out."""
    return actuated_joint_indices(plant)[1][:N_LEG_ACTUATORS]


def arm_joint_indices(plant) -> tuple:
    """(q indices, v indices) of the arm's joints, base to wrist."""
    qi, vi = actuated_joint_indices(plant)
    return qi[N_LEG_ACTUATORS:], vi[N_LEG_ACTUATORS:]


def floating_body(plant):
    """The robot's free body (the trunk, or a spec's floating_body): the plant's one floating base."""
    (index,) = plant.GetFloatingBaseBodies()
    return plant.get_body(index)


def effort_limits(plant) -> np.ndarray:
    """Effort limit (N m) of each actuator, in actuation order."""
    return np.array([plant.get_joint_actuator(i).effort_limit() for i in plant.GetJointActuatorIndices()])


def box_inertia(mass: float, size) -> tuple:
    """Principal moments (kg m^2) of a solid box of `size` = (a, b, c) m about its centre."""
    a, b, c = size
    return (mass * (b * b + c * c) / 12.0, mass * (a * a + c * c) / 12.0, mass * (a * a + b * b) / 12.0)


def _fmt(values) -> str:
    return " ".join(repr(float(v)) for v in values)


# Visual colours (rgba), so a replay shows the parts apart: trunk orange, legs grey, arm blue,
# gripper red.
COLOURS = {"trunk": (0.93, 0.48, 0.13, 1.0), "leg": (0.25, 0.25, 0.28, 1.0),
           "arm": (0.15, 0.35, 0.75, 1.0), "gripper": (0.8, 0.1, 0.1, 1.0)}


def _colour(name: str) -> tuple:
    if name == TRUNK:
        return COLOURS["trunk"]
    if name == "arm_gripper":
        return COLOURS["gripper"]
    return COLOURS["arm"] if name.startswith("arm_") else COLOURS["leg"]


def _link(name: str, mass: float, size, com, visual=None) -> str:
    if mass == 0.0:
        return f'  <link name="{name}"/>\n'
    ixx, iyy, izz = box_inertia(mass, size)
    return (
        f'  <link name="{name}">\n'
        f"    <inertial>\n"
        f'      <origin xyz="{_fmt(com)}" rpy="0 0 0"/>\n'
        f'      <mass value="{mass!r}"/>\n'
        f'      <inertia ixx="{ixx!r}" ixy="0" ixz="0" iyy="{iyy!r}" iyz="0" izz="{izz!r}"/>\n'
        f"    </inertial>\n"
        f"    <visual>\n"
        f'      <origin xyz="{_fmt(com if visual is None else visual)}" rpy="0 0 0"/>\n'
        f'      <geometry><box size="{_fmt(size)}"/></geometry>\n'
        f'      <material name="{name}_colour"><color rgba="{_fmt(_colour(name))}"/></material>\n'
        f"    </visual>\n"
        f"  </link>\n"
    )


def _joint(name, parent, child, xyz, axis, limits, effort, velocity) -> str:
    return (
        f'  <joint name="{name}" type="revolute">\n'
        f'    <parent link="{parent}"/>\n'
        f'    <child link="{child}"/>\n'
        f'    <origin xyz="{_fmt(xyz)}" rpy="0 0 0"/>\n'
        f'    <axis xyz="{_fmt(axis)}"/>\n'
        f'    <limit lower="{limits[0]!r}" upper="{limits[1]!r}" effort="{effort!r}" '
        f'velocity="{velocity!r}"/>\n'
        f"  </joint>\n"
    )


def _transmission(joint: str) -> str:
    return (
        f'  <transmission name="{joint}_transmission">\n'
        f"    <type>transmission_interface/SimpleTransmission</type>\n"
        f'    <joint name="{joint}"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>\n'
        f'    <actuator name="{joint}_motor"><mechanicalReduction>1</mechanicalReduction></actuator>\n'
        f"  </transmission>\n"
    )


def _fixed_frame(name: str, parent: str, xyz) -> str:
    return (
        f'  <frame name="{name}" link="{parent}" xyz="{_fmt(xyz)}" rpy="0 0 0"/>\n'
    )


X, Y, Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)


def MakeRobotUrdf(g: RobotGeometry = RobotGeometry()) -> str:
    """The URDF text of the robot for geometry `g` (Drake's URDF dialect: `<frame>` tags)."""
    parts = ['<?xml version="1.0"?>\n', "<!-- Generated by locosoil.models.robots.robot.MakeRobotUrdf; do not edit. -->\n"]
    parts.append('<robot name="locosoil_robot">\n')
    parts.append(_link(TRUNK, g.trunk_mass, g.trunk_size, g.trunk_com, visual=(0, 0, 0)))
    joints = []
    for leg in LEG_NAMES:
        hip, thigh, shank = f"{leg}_hip", f"{leg}_thigh", shank_body_name(leg)
        parts.append(_link(hip, 0.0, None, None))
        parts.append(_link(thigh, g.thigh_mass, g.thigh_size, (0, 0, -g.thigh_size[2] / 2)))
        parts.append(_link(shank, g.shank_mass, g.shank_size, (0, 0, -g.shank_size[2] / 2)))
        names = [leg_joint_name(leg, j) for j in LEG_JOINTS]
        lim, eff, vel = g.leg_limits, g.leg_effort, g.leg_velocity_limit
        parts.append(_joint(names[0], TRUNK, hip, g.hip_position(leg), X, lim[0], eff[0], vel))
        parts.append(_joint(names[1], hip, thigh, (0, 0, 0), Y, lim[1], eff[1], vel))
        parts.append(_joint(names[2], thigh, shank, (0, 0, -g.thigh_size[2]), Y, lim[2], eff[2], vel))
        parts.append(_fixed_frame(foot_frame_name(leg), shank, (0, 0, -g.shank_size[2])))
        joints += names
    L = g.arm_link_size[2]
    arm = [arm_joint_name(j) for j in ARM_JOINTS]
    links = ["arm_base", "arm_upper", "arm_forearm", "arm_wrist_1", "arm_wrist_2", "arm_gripper"]
    parts.append(_link(links[0], 0.0, None, None))
    parts.append(_link(links[1], g.upper_arm_mass, g.arm_link_size, (0, 0, L / 2)))
    parts.append(_link(links[2], g.forearm_mass, g.arm_link_size, (0, 0, L / 2)))
    parts.append(_link(links[3], 0.0, None, None))
    parts.append(_link(links[4], 0.0, None, None))
    cube = (g.gripper_size,) * 3
    parts.append(_link(links[5], g.gripper_mass, cube, (0, 0, 0)))
    origins = [g.arm_mount, (0, 0, 0), (0, 0, L), (0, 0, L), (0, 0, 0), (0, 0, 0)]
    axes = [Z, Y, Y, Z, Y, X]
    parents = [TRUNK] + links[:5]
    for i in range(6):
        parts.append(
            _joint(arm[i], parents[i], links[i], origins[i], axes[i], g.arm_limits[i], g.arm_effort[i],
                   g.arm_velocity_limit)
        )
    parts.append(_fixed_frame(END_EFFECTOR, links[5], (0, 0, 0)))
    joints += arm
    for j in joints:
        parts.append(_transmission(j))
    parts.append("</robot>\n")
    return "".join(parts)


def AddRobot(plant, geometry: RobotGeometry | None = None, trunk_xyz=None):
    """Adds the robot to `plant` (before Finalize) and makes the standing pose its default.

    Args:
        plant: a MultibodyPlant, not yet finalized.
        geometry: the geometry the URDF on disk was generated from (default RobotGeometry()).
            A different geometry is added from its generated URDF text instead of the file.
        trunk_xyz: p_WB (m) of the trunk in the default pose; default: the feet on z = 0.

    Returns:
        The robot's ModelInstanceIndex.
    """
    from pydrake.math import RigidTransform
    from pydrake.multibody.parsing import Parser

    g = geometry or RobotGeometry()
    parser = Parser(plant)
    parser.package_map().Add("locosoil", str(MODELS_DIR))
    if g == RobotGeometry():
        (instance,) = parser.AddModels(str(URDF_PATH))
    else:
        (instance,) = parser.AddModelsFromString(MakeRobotUrdf(g), "urdf")
    trunk = plant.GetBodyByName(TRUNK, instance)
    p_WB = np.array(trunk_xyz if trunk_xyz is not None else (0.0, 0.0, g.stand_height), dtype=float)
    plant.SetDefaultFloatingBaseBodyPose(trunk, RigidTransform(p_WB))
    for name, angle in g.standing_positions().items():
        plant.GetJointByName(name, instance).set_default_angle(angle)
    return instance


def main():
    """Rewrites locosoil_robot.urdf from RobotGeometry()."""
    URDF_PATH.write_text(MakeRobotUrdf())
    print(f"wrote {URDF_PATH}")


if __name__ == "__main__":
    main()
