"""The URDF against Table II and the choices written in locosoil.models.robots.robot."""

import numpy as np
import pytest

from locosoil.models.robots import robot
from locosoil.models.robots.robot import (
    ACTUATED_JOINTS,
    END_EFFECTOR,
    LEG_NAMES,
    MakeRobotUrdf,
    RobotGeometry,
    box_inertia,
    foot_frame_name,
)
from locosoil.models.soils.terrains import PaperTableIII

G = RobotGeometry()


def test_urdf_on_disk_is_the_generated_one():
    assert robot.URDF_PATH.read_text() == MakeRobotUrdf(G)


def test_dimensions(robot_plant):
    p = robot_plant
    assert p.num_positions() == 25 and p.num_velocities() == 24
    assert p.num_actuators() == 18
    names = [p.get_joint_actuator(i).joint().name() for i in p.GetJointActuatorIndices()]
    assert tuple(names) == ACTUATED_JOINTS


def test_masses(robot_plant):
    ctx = robot_plant.CreateDefaultContext()
    assert robot_plant.CalcTotalMass(ctx) == pytest.approx(75.0, abs=1e-12)
    legs = sum(robot_plant.GetBodyByName(f"{leg}_{part}").default_mass()
               for leg in LEG_NAMES for part in ("thigh", "shank"))
    arm = sum(robot_plant.GetBodyByName(b).default_mass() for b in ("arm_upper", "arm_forearm", "arm_gripper"))
    assert legs == pytest.approx(20.0, abs=1e-12)
    assert arm == pytest.approx(5.0, abs=1e-12)
    assert robot_plant.GetBodyByName("trunk").default_mass() == 50.0


@pytest.mark.parametrize(
    "body, mass, size",
    [("trunk", G.trunk_mass, G.trunk_size)]
    + [(f"{leg}_thigh", G.thigh_mass, G.thigh_size) for leg in LEG_NAMES]
    + [(f"{leg}_shank", G.shank_mass, G.shank_size) for leg in LEG_NAMES]
    + [("arm_upper", G.upper_arm_mass, G.arm_link_size), ("arm_forearm", G.forearm_mass, G.arm_link_size),
       ("arm_gripper", G.gripper_mass, (G.gripper_size,) * 3)],
)
def test_link_inertia_is_its_box(robot_plant, body, mass, size):
    inertia = robot_plant.GetBodyByName(body).default_spatial_inertia()
    I_com = inertia.Shift(inertia.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
    # Closed form, solid box about its centre: m (b^2 + c^2) / 12, ...
    np.testing.assert_allclose(I_com, np.diag(box_inertia(mass, size)), atol=1e-9, rtol=0)


def test_frames_where_the_geometry_puts_them(robot_plant):
    ctx = robot_plant.CreateDefaultContext()
    for leg in LEG_NAMES:
        p = robot_plant.GetFrameByName(foot_frame_name(leg)).CalcPoseInWorld(ctx).translation()
        hip = np.array(G.hip_position(leg))
        # The standing pose puts each foot right below its hip, on the undeformed ground.
        np.testing.assert_allclose(p, [hip[0], hip[1], 0.0], atol=1e-12)
    p_WE = robot_plant.GetFrameByName(END_EFFECTOR).CalcPoseInWorld(ctx).translation()
    shoulder = G.shoulder_position_standing()
    L = G.arm_link_size[2]
    a1, a2 = G.stand_arm[1], G.stand_arm[1] + G.stand_arm[2]
    expected = shoulder + L * np.array([np.sin(a1), 0, np.cos(a1)]) + L * np.array([np.sin(a2), 0, np.cos(a2)])
    np.testing.assert_allclose(p_WE, expected, atol=1e-12)


def test_table_III_targets_are_inside_the_reach():
    shoulder = G.shoulder_position_standing()
    rows = PaperTableIII()
    assert len(rows) == 12
    for row in rows:
        distance = np.linalg.norm(np.array(row.target) - shoulder)
        # 10 % margin from the stretched arm, so that no target needs a singular arm.
        assert 0.3 < distance < 0.9 * G.arm_reach, (row, distance)
