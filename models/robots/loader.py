"""A robot spec (models/robots/spec.py) into a MultibodyPlant, checked against its URDF, and the
figures `locosoil robots` lists.

`AddRobotFromSpec(plant, spec)` resolves the URDF (a file beside the spec, or inside an installed
distribution such as example-robot-data) and its `package://` folders, adds it (and the arm's URDF,
welded at the mount), adds the actuators, effort limits and damping the URDF lacks, and sets the
standing pose as the plant's default (the floating body at the origin). It makes the plant read as
the paper robot's does, which is what every controller relies on:
- the actuation order is the legs' (LEG_ORDER, each from the trunk out) then the arm's, base to
  wrist (the URDF's transmissions name which joints are actuated, `actuators` adds joints without
  one; effort limits from the URDF's `<limit effort>` unless `effort_limits` names the joint);
- a locked joint (`arm.locked`) is welded at its standing value: the plant has 24 degrees of
  freedom, as the paper robot has;
- frames named as the paper robot's (`robot.foot_frame_name(leg)`, `robot.END_EFFECTOR`) sit at each
  foot's point (its sphere's centre; the radius is the spec's) and at the end-effector point.
Every name the spec gives is looked up in the plant first: one that the URDF does not have is a
ParameterError naming the field and listing what the URDF does have.

`RobotFacts(spec)`: mass (kg), degrees of freedom, standing height (m: the floating body above the
ground with the feet's spheres touching z = 0 in the standing pose), arm reach (m: the largest
distance from the arm's first joint to the end-effector point over ARM_REACH_SAMPLES seeded samples
of its joint limits), source and license.
"""

import contextlib
import dataclasses
import importlib.metadata
import logging
import math
from pathlib import Path

import numpy as np

from locosoil.models.errors import ParameterError
from locosoil.models.robots.spec import RobotSpec
from locosoil.models.robots.urdf_text import UrdfText

ARM_REACH_SAMPLES = 4096
ARM_REACH_SEED = 0


def _Root(distribution, spec: RobotSpec, field: str) -> Path:
    """The folder a path starts from: the distribution's install root, or the spec's folder."""
    if distribution is None:
        return Path(spec.spec_dir)
    try:
        return Path(importlib.metadata.distribution(distribution).locate_file(""))
    except importlib.metadata.PackageNotFoundError:
        raise ParameterError(f"robot {spec.name}: {field}.distribution = {distribution!r} is not installed: "
                             f"allowed an installed distribution (pip install {distribution}; "
                             "the `robots` extra installs example-robot-data)") from None


def ResolveUrdf(spec: RobotSpec, field: str = "urdf") -> tuple:
    """(URDF path, {package name: folder}) of the spec's `field` ("urdf" or "arm_urdf")."""
    source = getattr(spec, field)
    path = _Root(source.distribution, spec, field) / source.path
    if not path.is_file():
        raise ParameterError(f"robot {spec.name}: {field}.path = {source.path!r} does not exist (looked at {path})")
    packages = {}
    for i, p in enumerate(source.packages):
        folder = _Root(p.distribution if p.distribution is not None else source.distribution, spec,
                       f"{field}.packages[{i}]") / p.path
        if not folder.is_dir():
            raise ParameterError(f"robot {spec.name}: {field}.packages[{i}].path = {p.path!r} is not a folder "
                                 f"(looked at {folder})")
        packages[p.name] = str(folder)
    return path, packages


@contextlib.contextmanager
def _QuietParser():
    """Drake's parser warns about URDF contents it ignores (joint friction, a near-singular
    inertia of a massless link); those are the models' own and are listed by `locosoil robots`
    only through their effect. Errors still raise."""
    log = logging.getLogger("drake")
    level = log.level
    log.setLevel(logging.ERROR)
    try:
        yield
    finally:
        log.setLevel(level)


def _Listing(names, limit: int = 40) -> str:
    names = sorted(names)
    return ", ".join(names[:limit]) + (f", ... ({len(names)} in all)" if len(names) > limit else "")


class RobotModel:
    """What AddRobotFromSpec added: the model instances and the spec's names resolved in the plant."""

    def __init__(self, spec: RobotSpec, instances: list):
        self.spec = spec
        self.instances = instances


def RobotModelIn(plant, spec: RobotSpec) -> RobotModel:
    """The RobotModel of a plant built by AddRobotFromSpec (its model instances: all but the world's
    and the default one)."""
    from pydrake.multibody.tree import ModelInstanceIndex

    instances = [ModelInstanceIndex(i) for i in range(2, plant.num_model_instances())
                 if plant.GetBodyIndices(ModelInstanceIndex(i))]
    return RobotModel(spec, instances)


def _CheckNames(plant, spec: RobotSpec, instances, urdf_name: str):
    bodies = {plant.get_body(b).name() for i in instances for b in plant.GetBodyIndices(i)}
    movable = {plant.get_joint(j).name() for i in instances for j in plant.GetJointIndices(i)
               if plant.get_joint(j).num_velocities() == 1}
    welded = {plant.get_joint(j).name() for i in instances for j in plant.GetJointIndices(i)
              if plant.get_joint(j).num_velocities() == 0}
    locked = set(spec.arm.locked) & welded  # welded by UrdfText at their standing value

    def need(name, field, universe, what):
        if name not in universe:
            raise ParameterError(f"robot {spec.name}: {field} = {name!r} is not a {what} of {urdf_name}: "
                                 f"it has {_Listing(universe)}")

    need(spec.floating_body, "floating_body", bodies, "body")
    for leg, s in spec.legs.by_name().items():
        for k, j in enumerate(s.joints):
            need(j, f"legs.{leg}.joints[{k}]", movable, "one-DoF joint")
        need(s.foot.body, f"legs.{leg}.foot.body", bodies, "body")
    for k, j in enumerate(spec.arm.joints):
        need(j, f"arm.joints[{k}]", movable, "one-DoF joint")
    for k, j in enumerate(spec.arm.locked):
        need(j, f"arm.locked[{k}]", movable | locked, "one-DoF joint")
    need(spec.arm.end_effector.body, "arm.end_effector.body", bodies, "body")
    for j in spec.standing:
        need(j, f"standing.{j}", movable | locked, "one-DoF joint")
    for field in ("effort_limits", "damping"):
        values = getattr(spec, field)
        for j in (values.values if values is not None else {}):
            need(j, f"{field}.values.{j}", movable, "one-DoF joint")
    for j in (spec.actuators.joints if spec.actuators is not None else []):
        need(j, f"actuators.joints.{j}", movable, "one-DoF joint")


def AddRobotFromSpec(plant, spec: RobotSpec, light_visuals: bool = False, model_error=None) -> RobotModel:
    """Adds the robot to `plant` (not yet finalized); see the module docstring. `light_visuals`:
    draw the links by their collision geometry (a replay's page stays small; _LightVisuals).
    `model_error`: (seed, mass, com, length), the controllers' model perturbed so (urdf_text.
    PerturbUrdf; each URDF its own draws); None: the spec's robot as it is."""
    from pydrake.math import RigidTransform, RollPitchYaw
    from pydrake.multibody.parsing import Parser

    path, packages = ResolveUrdf(spec, "urdf")
    parser = Parser(plant)
    for name, folder in packages.items():
        if not parser.package_map().Contains(name):
            parser.package_map().Add(name, folder)
    locked = {name: spec.standing.get(name, 0.0) for name in spec.arm.locked}
    perturbs = [None, None]
    if model_error is not None:
        from locosoil.models.robots.urdf_text import PerturbUrdf

        seed, m, c, l = model_error
        perturbs = [lambda root, k=k: PerturbUrdf(root, np.random.default_rng([int(seed), 0x90DE1, k]), m, c, l,
                                                  spec.floating_body) for k in (0, 1)]
    with _QuietParser():
        text, actuated, efforts = UrdfText(path, locked=locked, light=packages if light_visuals else None,
                                           perturb=perturbs[0])
        instances = list(parser.AddModelsFromString(text, "urdf"))
        if spec.arm_urdf is not None:
            arm_path, arm_packages = ResolveUrdf(spec, "arm_urdf")
            for name, folder in arm_packages.items():
                if not parser.package_map().Contains(name):
                    parser.package_map().Add(name, folder)
            text, arm_actuated, arm_efforts = UrdfText(arm_path, arm=True, locked=locked,
                                                        light=arm_packages if light_visuals else None,
                                                        perturb=perturbs[1])
            actuated, efforts = actuated + arm_actuated, {**efforts, **arm_efforts}
            arm = list(parser.AddModelsFromString(text, "urdf"))
            base_bodies = {plant.get_body(b).name() for i in instances for b in plant.GetBodyIndices(i)}
            if spec.mount.parent not in base_bodies:
                raise ParameterError(f"robot {spec.name}: mount.parent = {spec.mount.parent!r} is not a body of "
                                     f"{path.name}: it has {_Listing(base_bodies)}")
            arm_bodies = {plant.get_body(b).name() for i in arm for b in plant.GetBodyIndices(i)}
            if spec.mount.child not in arm_bodies:
                raise ParameterError(f"robot {spec.name}: mount.child = {spec.mount.child!r} is not a body of "
                                     f"{arm_path.name}: it has {_Listing(arm_bodies)}")
            X_PC = RigidTransform(RollPitchYaw(spec.mount.rpy), spec.mount.xyz)
            plant.WeldFrames(_Body(plant, spec.mount.parent, instances).body_frame(),
                             _Body(plant, spec.mount.child, arm).body_frame(), X_PC)
            instances += arm
    _CheckNames(plant, spec, instances, path.name if spec.arm_urdf is None else f"{path.name} + {arm_path.name}")
    _AddActuation(plant, spec, instances, actuated, efforts)
    for name, q in spec.standing.items():
        if name not in locked:
            _Joint(plant, name, instances).set_default_angle(q)
    _AddNamedFrames(plant, spec, instances)
    return RobotModel(spec, instances)


def _AddNamedFrames(plant, spec: RobotSpec, instances):
    """The paper robot's frame names on this robot: each foot's point and the end-effector point."""
    from pydrake.math import RigidTransform
    from pydrake.multibody.tree import FixedOffsetFrame

    from locosoil.models.robots.robot import END_EFFECTOR, foot_frame_name

    points = [(foot_frame_name(leg), s.foot, f"legs.{leg}.foot") for leg, s in spec.legs.by_name().items()]
    for name, point, field in points + [(END_EFFECTOR, spec.arm.end_effector, "arm.end_effector")]:
        body = _Body(plant, point.body, instances)
        if plant.HasFrameNamed(name, body.model_instance()):  # the paper robot's URDF has them
            frame = plant.GetFrameByName(name, body.model_instance())
            X = frame.GetFixedPoseInBodyFrame()
            if frame.body().index() == body.index() and np.allclose(X.translation(), point.offset, atol=1e-12):
                continue
            raise ParameterError(f"robot {spec.name}: {field}: the URDF has a frame named {name!r} elsewhere than "
                                 "this point, a name locosoil gives it: allowed a URDF without such a frame")
        plant.AddFrame(FixedOffsetFrame(name, body.body_frame(), RigidTransform(np.asarray(point.offset, float))))


def _Body(plant, name, instances):
    for i in instances:
        if plant.HasBodyNamed(name, i):
            return plant.GetBodyByName(name, i)
    raise KeyError(name)


def _Joint(plant, name, instances):
    for i in instances:
        if plant.HasJointNamed(name, i):
            return plant.GetJointByName(name, i)
    raise KeyError(name)


def _AddActuation(plant, spec: RobotSpec, instances, actuated: list, efforts: dict):
    """One actuator per leg and arm joint, in locosoil's actuation order (the legs in LEG_ORDER, then
    the arm), for the joints the URDF's transmissions name (`actuated`) or the spec's `actuators`
    adds; the effort limit from the spec's `effort_limits`, else the URDF's (`efforts`), else none;
    the spec's damping on every joint it names."""
    limits = spec.effort_limits.values if spec.effort_limits is not None else {}
    extra = spec.actuators.joints if spec.actuators is not None else []
    wanted = spec.leg_joints() + list(spec.arm.joints)
    stray = sorted(set(actuated) - set(wanted))
    if stray:
        raise ParameterError(f"robot {spec.name}: the URDF actuates {stray[0]!r}, which is neither a leg's nor the "
                             "arm's joint: allowed transmissions on legs.*.joints and arm.joints only")
    for name in wanted:
        if name not in actuated and name not in extra:
            raise ParameterError(f"robot {spec.name}: joint {name!r} has no transmission in the URDF: allowed "
                                 "listing it in actuators.joints (with its source)")
        effort = limits.get(name, efforts.get(name, math.inf))
        plant.AddJointActuator(f"{name}_actuator", _Joint(plant, name, instances), effort)
    for name, d in (spec.damping.values.items() if spec.damping is not None else []):
        _Joint(plant, name, instances).set_default_damping(d)


def StandingPlant(spec: RobotSpec, time_step: float = 0.0, model_error=None):
    """(plant, context, model) of the robot alone, finalized, in its standing pose with the floating
    body at the origin (the feet below it); `model_error`: AddRobotFromSpec's (the controllers' belief)."""
    from pydrake.multibody.plant import MultibodyPlant

    plant = MultibodyPlant(time_step)
    model = AddRobotFromSpec(plant, spec, model_error=model_error)
    plant.Finalize()
    return plant, plant.CreateDefaultContext(), model


def FootPositions(plant, context, spec: RobotSpec, model: RobotModel) -> np.ndarray:
    """p_WF (4 x 3, m, LEG_ORDER) of the feet's points (the spheres' centres) at the context."""
    world = plant.world_frame()
    out = []
    for leg in spec.legs.by_name().values():
        body = _Body(plant, leg.foot.body, model.instances)
        out.append(plant.CalcPointsPositions(context, body.body_frame(), np.asarray(leg.foot.offset, float),
                                             world)[:, 0])
    return np.array(out)


def RobotFacts(spec: RobotSpec) -> dict:
    """The figures `locosoil robots` lists (module docstring)."""
    plant, ctx, model = StandingPlant(spec)
    bodies = [plant.get_body(b) for i in model.instances for b in plant.GetBodyIndices(i)]
    mass = float(sum(b.get_mass(ctx) for b in bodies))
    stand_height = StandingHeight(plant, ctx, spec, model)
    return {"name": spec.name, "description": spec.description, "mass_kg": mass,
            "dof": plant.num_velocities(), "leg_joints": len(spec.leg_joints()), "arm_joints": len(spec.arm.joints),
            "locked_joints": len(spec.arm.locked), "actuators": plant.num_actuators(),
            "standing_height_m": stand_height, "arm_reach_m": ArmReach(plant, ctx, spec, model),
            "gripper_rpy_deg": GripperRpy(plant, ctx), "source": spec.source, "license": spec.license,
            "gain_overrides": dataclasses.asdict(spec.gain_overrides) if spec.gain_overrides is not None else None}


def GripperRpy(plant, context) -> list:
    """The end-effector frame's orientation R_WE at the context's configuration (the standing
    pose by default) as roll, pitch, yaw (deg, Drake's RollPitchYaw, rounded to 1e-6 deg): what
    `target_rpy` holds the gripper at standing."""
    from pydrake.math import RollPitchYaw

    from locosoil.models.robots.robot import END_EFFECTOR

    R = plant.GetFrameByName(END_EFFECTOR).CalcPoseInWorld(context).rotation()
    return [round(float(a), 6) for a in np.degrees(RollPitchYaw(R).vector())]


def StandingHeight(plant, context, spec: RobotSpec, model: RobotModel) -> float:
    """The floating body's height (m) above the feet's lowest points (their spheres' bottoms),
    at the context's configuration (the standing pose by default)."""
    feet = FootPositions(plant, context, spec, model)
    radii = np.array([leg.foot.radius for leg in spec.legs.by_name().values()])
    floating = _Body(plant, spec.floating_body, model.instances)
    z_body = plant.EvalBodyPoseInWorld(context, floating).translation()[2]
    return float(z_body - np.mean(feet[:, 2] - radii))


def ArmReach(plant, context, spec: RobotSpec, model: RobotModel) -> float:
    """The largest distance (m) from the arm's first joint to the end-effector point over
    ARM_REACH_SAMPLES seeded samples of the arm joints' limits (unbounded: +-pi)."""
    rng = np.random.default_rng(ARM_REACH_SEED)
    joints = [_Joint(plant, j, model.instances) for j in spec.arm.joints]
    lo = np.array([j.position_lower_limits()[0] if math.isfinite(j.position_lower_limits()[0]) else -math.pi
                   for j in joints])
    hi = np.array([j.position_upper_limits()[0] if math.isfinite(j.position_upper_limits()[0]) else math.pi
                   for j in joints])
    ctx = context.Clone()
    ee = _Body(plant, spec.arm.end_effector.body, model.instances)
    offset = np.asarray(spec.arm.end_effector.offset, float)
    world = plant.world_frame()
    best = 0.0
    for q in rng.uniform(lo, hi, size=(ARM_REACH_SAMPLES, len(joints))):
        for j, v in zip(joints, q):
            j.set_angle(ctx, v)
        X_WJ = joints[0].frame_on_child().CalcPoseInWorld(ctx)
        p = plant.CalcPointsPositions(ctx, ee.body_frame(), offset, world)[:, 0]
        best = max(best, float(np.linalg.norm(p - X_WJ.translation())))
    return best


def RobotScales(plant, context, spec: RobotSpec, model: RobotModel) -> dict:
    """The sizes the gain rule scales by: mass (kg), leg_length (m: a leg's second joint to its foot
    point with the leg straight, the mean of the four), arm_mass (kg: the bodies outboard of the arm's
    first joint), arm_reach (m, ArmReach)."""
    ctx = context.Clone()
    bodies = [plant.get_body(b) for i in model.instances for b in plant.GetBodyIndices(i)]
    lengths = []
    for leg in spec.legs.by_name().values():
        joints = [_Joint(plant, j, model.instances) for j in leg.joints]
        for j in joints:
            j.set_angle(ctx, 0.0)
        hip = joints[1].frame_on_child().CalcPoseInWorld(ctx).translation()
        foot = plant.CalcPointsPositions(ctx, _Body(plant, leg.foot.body, model.instances).body_frame(),
                                         np.asarray(leg.foot.offset, float), plant.world_frame())[:, 0]
        lengths.append(float(np.linalg.norm(foot - hip)))
    first = _Joint(plant, spec.arm.joints[0], model.instances)
    outboard = set(int(b) for b in plant.GetBodiesKinematicallyAffectedBy([first.index()]))
    arm_mass = float(sum(b.get_mass(context) for b in bodies if int(b.index()) in outboard))
    return {"mass": float(sum(b.get_mass(context) for b in bodies)), "leg_length": float(np.mean(lengths)),
            "arm_mass": arm_mass, "arm_reach": ArmReach(plant, context, spec, model)}


def FootPoints(plant, spec: RobotSpec, model: RobotModel) -> list:
    """(floating Body, joint names, foot Body, foot point (m), radius (m)) per leg (LEG_ORDER): the
    legs as systems.multibody.serial_leg and the soil take them."""
    floating = _Body(plant, spec.floating_body, model.instances)
    return [(floating, list(leg.joints), _Body(plant, leg.foot.body, model.instances),
             np.asarray(leg.foot.offset, float), float(leg.foot.radius)) for leg in spec.legs.by_name().values()]
