"""The peer's floor for `locosoil bench`: MuJoCo stepping the same robot (the URDF, converted in
code), with position-PD actuators at the baseline's gains, four point-like foot contacts on a
ground plane, at 0.5 ms with the implicitfast integrator. Only with the optional `mujoco`
package (the `bench` extra); `MujocoFloor` returns None without it.

The conversion: MuJoCo reads the URDF (Drake's `<frame>` and `<transmission>` tags removed; the
visuals kept; the universal joints' massless hip links bounded to 1e-4 kg, MuJoCo's rule), its MJCF is then given a free joint on the trunk, a 1 cm sphere at each foot
point (the only geoms that collide, and only with the ground), one position actuator per joint
(kp, kv of JointPdParams), the standing pose as the initial state and as the setpoint.
"""

import re
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from locosoil.models.robots.robot import ACTUATED_JOINTS, LEG_NAMES, URDF_PATH, RobotGeometry
from locosoil.systems.control.joint_pd_controller import JointPdParams

URDF = URDF_PATH  # the paper robot's URDF, as models.robots.robot writes it
FOOT_RADIUS = 0.01  # m, the point-like foot contact
TIME_STEP = 5e-4  # s, the paper's step


def _mujoco():
    try:
        import mujoco
    except ImportError:
        return None
    return mujoco


def MujocoXml(mujoco) -> str:
    """The MJCF of the locosoil robot standing on a plane (see the module docstring)."""
    text = URDF.read_text()
    text = re.sub(r"<frame [^>]*/>", "", text)
    text = re.sub(r"<transmission.*?</transmission>", "", text, flags=re.S)
    text = text.replace("<robot name=\"locosoil_robot\">", "<robot name=\"locosoil_robot\"><mujoco><compiler "
                        "discardvisual=\"false\" fusestatic=\"false\" boundmass=\"1e-4\" boundinertia=\"1e-8\"/></mujoco>")
    model = mujoco.MjModel.from_xml_string(text)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "robot.xml"
        mujoco.mj_saveLastXML(str(path), model)
        root = ET.fromstring(path.read_text())
    ET.SubElement(root, "option", timestep=str(TIME_STEP), integrator="implicitfast")
    world = root.find("worldbody")
    for geom in root.iter("geom"):  # the robot's own geoms do not collide
        geom.set("contype", "0")
        geom.set("conaffinity", "0")
    ET.SubElement(world, "geom", name="ground", type="plane", size="5 5 0.1", contype="0", conaffinity="1")
    trunk = world.find("body")
    trunk.insert(0, ET.Element("freejoint", name="root"))
    trunk.set("pos", f"0 0 {RobotGeometry().stand_height}")
    for body in root.iter("body"):
        if body.get("name", "").endswith("_shank"):
            ET.SubElement(body, "geom", name=body.get("name").replace("_shank", "_foot"), type="sphere",
                          size=str(FOOT_RADIUS), pos=f"0 0 {-0.4 - FOOT_RADIUS}", contype="1", conaffinity="0")
    gains = JointPdParams()
    actuators = ET.SubElement(root, "actuator")
    for joint in ACTUATED_JOINTS:
        if joint.startswith("arm_wrist"):
            kp, kv = gains.wrist_kp, gains.wrist_kd
        elif joint.startswith("arm"):
            kp, kv = gains.arm_kp, gains.arm_kd
        else:
            kp, kv = gains.leg_kp, gains.leg_kd
        ET.SubElement(actuators, "position", joint=joint, kp=str(kp), kv=str(kv))
    return ET.tostring(root, encoding="unicode")


def MujocoFloor(duration: float = 2.0, repeats: int = 2) -> dict:
    """{"version", "step_us", "realtime_factor", "trunk_height_end"} of MuJoCo holding the
    standing pose for `duration` s (the fastest of `repeats`), or None without mujoco."""
    mujoco = _mujoco()
    if mujoco is None:
        return None
    model = mujoco.MjModel.from_xml_string(MujocoXml(mujoco))
    stand = RobotGeometry().standing_positions()
    q_des = np.array([stand[j] for j in ACTUATED_JOINTS])
    steps = int(round(duration / TIME_STEP))
    best, height = np.inf, None
    for _ in range(max(1, repeats)):
        data = mujoco.MjData(model)
        for j in ACTUATED_JOINTS:
            data.qpos[model.joint(j).qposadr[0]] = stand[j]
        data.ctrl[:] = q_des
        mujoco.mj_forward(model, data)
        # Settle the feet onto the plane: lower the trunk until the lowest foot touches it.
        feet = [model.geom(f"{leg}_foot").id for leg in LEG_NAMES]
        data.qpos[2] -= min(data.geom_xpos[g][2] for g in feet) - FOOT_RADIUS
        t0 = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(model, data)
        best = min(best, time.perf_counter() - t0)
        height = float(data.qpos[2])
    return {"version": mujoco.__version__, "step_us": best / steps * 1e6, "realtime_factor": duration / best,
            "trunk_height_end": height}
