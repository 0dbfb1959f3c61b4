"""The URDF text as locosoil adds a robot spec's URDF (models/robots/loader.py): its collision
geometry dropped (the soil is the only contact), relative mesh paths made absolute, an arm's
`world` link dropped, its transmissions taken out (the loader adds the actuators in locosoil's
order), its locked joints welded, and, for a replay, its links drawn light (_LightVisuals).
"""

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np


LIGHT_MESH_BYTES = 256 * 1024  # a light replay's largest mesh file; a larger one is drawn as a box


def _LightVisuals(root, path: Path, packages: dict):
    """Each link drawn by its collision geometry (primitives, and meshes under LIGHT_MESH_BYTES) in
    place of its visual meshes (tens of MB for the Unitree models, embedded in every replay page),
    or, where the collision mesh is larger, by the solid box of the link's mass and inertia."""
    for link in root.findall("link"):
        for visual in link.findall("visual"):
            link.remove(visual)
        for collision in link.findall("collision"):
            geometry = collision.find("geometry")
            mesh = geometry.find("mesh") if geometry is not None else None
            if mesh is not None and _MeshBytes(mesh.get("filename", ""), path, packages) > LIGHT_MESH_BYTES:
                box = _InertiaBox(link)
                if box is None:
                    continue
                xyz, size = box
                collision = ET.Element("collision")
                ET.SubElement(collision, "origin", xyz=" ".join(map(repr, xyz)))
                ET.SubElement(ET.SubElement(collision, "geometry"), "box", size=" ".join(map(repr, size)))
            visual = ET.SubElement(link, "visual")
            for child in collision:
                visual.append(child)
            material = ET.SubElement(visual, "material", name="light")
            ET.SubElement(material, "color", rgba="0.55 0.57 0.6 1")


def _MeshBytes(filename: str, path: Path, packages: dict) -> int:
    if filename.startswith("package://"):
        name, _, rest = filename[len("package://"):].partition("/")
        file = Path(packages.get(name, "")) / rest
    else:
        file = Path(filename) if Path(filename).is_absolute() else path.parent / filename
    return file.stat().st_size if file.is_file() else 0


def _InertiaBox(link):
    """(xyz, size) (m) of the solid box of a link's mass and principal moments, or None (massless)."""
    inertial = link.find("inertial")
    if inertial is None or inertial.find("mass") is None or inertial.find("inertia") is None:
        return None
    m = float(inertial.find("mass").get("value"))
    inertia = inertial.find("inertia")
    I = [float(inertia.get(k, 0.0)) for k in ("ixx", "iyy", "izz")]
    if m <= 0.0:
        return None
    size = [math.sqrt(max(6.0 * (I[(k + 1) % 3] + I[(k + 2) % 3] - I[k]) / m, 1e-6)) for k in range(3)]
    origin = inertial.find("origin")
    xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
    return xyz, size


def PerturbUrdf(root, rng, mass: float, com: float, length: float, floating: str = None):
    """A model error in the URDF tree `root`, in place: every link's mass and inertia x (1 +
    U(-mass, mass)), the `floating` link's centre of mass moved by U(-com, com) (m) per axis, and
    every moving joint's origin (the link lengths between joints) x (1 + U(-length, length)); the
    draws from `rng` in the file's order (models.robots.robot.PerturbedGeometry's numbers)."""
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None or inertial.find("mass") is None:
            continue
        k = 1.0 + mass * rng.uniform(-1.0, 1.0)
        m = inertial.find("mass")
        m.set("value", repr(float(m.get("value")) * k))
        inertia = inertial.find("inertia")
        for name in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz") if inertia is not None else ():
            if inertia.get(name) is not None:
                inertia.set(name, repr(float(inertia.get(name)) * k))
        if link.get("name") == floating:
            origin = inertial.find("origin")
            if origin is None:
                origin = ET.SubElement(inertial, "origin")
            xyz = np.array([float(v) for v in origin.get("xyz", "0 0 0").split()]) + com * rng.uniform(-1.0, 1.0, 3)
            origin.set("xyz", " ".join(repr(float(v)) for v in xyz))
    for joint in root.findall("joint"):
        origin = joint.find("origin")
        if joint.get("type") == "fixed" or origin is None:
            continue
        k = 1.0 + length * rng.uniform(-1.0, 1.0)
        origin.set("xyz", " ".join(repr(float(v) * k) for v in origin.get("xyz", "0 0 0").split()))


def UrdfText(path: Path, arm: bool = False, locked: dict = None, light: dict = None, perturb=None) -> tuple:
    """(text, actuated joints, effort limits) of the URDF as locosoil adds it: without its <collision>
    geometry (the soil system is the only contact, and Drake takes convex hulls of .obj, .vtk and
    .gltf meshes only, not the Unitree models' .stl), its relative mesh paths made absolute; an arm's
    without any `world` link (and the joints to it): it is welded at the mount. Its transmissions are
    taken out (their joints returned: AddRobotFromSpec adds the actuators in locosoil's order), with
    each joint's `<limit effort>` (N m); each joint in `locked` (name -> angle, rad) becomes a fixed
    joint at that angle about its axis. `light`: the package folders (name -> folder), to draw the
    links by _LightVisuals; None: the URDF's visuals. `perturb`: a function of the parsed tree
    (PerturbUrdf's, bound to its numbers), applied before anything else: a model error."""
    from pydrake.common.eigen_geometry import AngleAxis
    from pydrake.math import RollPitchYaw, RotationMatrix

    root = ET.parse(path).getroot()
    if perturb is not None:
        perturb(root)
    if light is not None:
        _LightVisuals(root, path, light)
    for link in root.findall("link"):
        for collision in link.findall("collision"):
            link.remove(collision)
    actuated = []
    for t in root.findall("transmission"):  # a locked joint's is dropped with it: a weld has no actuator
        actuated += [j.get("name") for j in t.findall("joint") if j.get("name") not in (locked or {})]
        root.remove(t)
    efforts = {}
    for joint in root.findall("joint"):
        limit = joint.find("limit")
        if limit is not None and limit.get("effort") is not None:
            efforts[joint.get("name")] = float(limit.get("effort"))
        if joint.get("name") in (locked or {}):
            origin = joint.find("origin")
            if origin is None:
                origin = ET.SubElement(joint, "origin")
            xyz = [float(v) for v in origin.get("xyz", "0 0 0").split()]
            rpy = [float(v) for v in origin.get("rpy", "0 0 0").split()]
            axis = joint.find("axis")
            a = np.array([float(v) for v in (axis.get("xyz", "1 0 0") if axis is not None else "1 0 0").split()])
            a, q = a / np.linalg.norm(a), locked[joint.get("name")]
            R0 = RollPitchYaw(rpy).ToRotationMatrix()
            if joint.get("type") == "prismatic":  # welded q (m) along its axis
                xyz = list(np.asarray(xyz) + R0.matrix() @ (q * a))
            else:  # revolute or continuous: welded q (rad) about its axis
                rpy = RollPitchYaw(R0 @ RotationMatrix(AngleAxis(q, a))).vector()
            origin.set("rpy", " ".join(repr(float(v)) for v in rpy))
            origin.set("xyz", " ".join(repr(float(v)) for v in xyz))
            joint.set("type", "fixed")
            for child in [c for c in joint if c.tag in ("axis", "limit", "dynamics", "mimic", "safety_controller")]:
                joint.remove(child)
    for mesh in root.iter("mesh"):
        name = mesh.get("filename", "")
        if name and "://" not in name and not Path(name).is_absolute():
            mesh.set("filename", str((path.parent / name).resolve()))
    if arm:
        for link in [e for e in root.findall("link") if e.get("name") == "world"]:
            root.remove(link)
        for joint in [e for e in root.findall("joint") if e.find("parent") is not None
                      and e.find("parent").get("link") == "world"]:
            root.remove(joint)
    return ET.tostring(root, encoding="unicode"), actuated, efforts
