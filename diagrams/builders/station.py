"""The station: MultibodyPlant with the robot, SceneGraph and the soil, no controller.

It is the system that the controllers close the loop around and that the analysis linearizes.
Ports of the returned Diagram:
- input `actuation` (18, N m, the plant's actuation order: legs then arm), fed to the plant and
  to the soil (the implicit soil predicts the plant's step with it);
- input `applied_spatial_force` (a list of ExternallyAppliedSpatialForce): extra disturbances on
  the robot (with the scenario's push, if any, added by a SpatialForceSum); optional: left
  unconnected and unfixed, it adds nothing. The soil's forces reach the plant as generalized
  forces (`applied_generalized_force`);
- the scenario's payload, if any, is a 3 cm sphere welded at the end-effector point;
- outputs `state` ([q; v], 25 + 24), `contact_state` (SoilContactForce's), `body_poses`,
  `body_spatial_velocities`, `body_spatial_accelerations` (for an IMU), and on a
  Bekker soil `footprints` (BekkerSoilForce's).
On a Bekker soil the soil system is BekkerSoilForce, and a robot left at its default pose is put
down at its static sinkage (`put_down.PutDownAtStaticSinkage`: each pad at the closed-form sinkage
of its own load in the static balance, its footprint pressed there quasi-statically): a plastic
soil remembers the peak of a dynamic drop. With a `ground` (a height map, soil patches) the soil
follows the map under each foot and the robot is put down on it the same way, on any soil.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from locosoil.diagrams.scenario.schema import PAPER_TIME_STEP, ResolveSoil, Scenario
from locosoil.diagrams.scenario.soils import is_bekker
from locosoil.models.robots.loader import AddRobotFromSpec, FootPoints
from locosoil.models.robots.robot import END_EFFECTOR, AddRobot, RobotGeometry
from locosoil.models.robots.spec import DEFAULT_ROBOT
from locosoil.models.errors import ParameterError
from locosoil.models.soils.terrains import SoilParameters
from locosoil.systems.soil import bekker_law
from locosoil.systems.soil.bekker_soil_force import BekkerSoilForce
from locosoil.systems.soil.soil_contact_force import MOBILITY_REFRESH_STEPS, SoilContactForce
from locosoil.systems.soil.soil_law import SoilLaw, explicit_step_bound
from locosoil.diagrams.builders.put_down import PutDownAtStaticSinkage
from locosoil.systems.soil.ground_frames import KernelGround
from locosoil.systems.scene.spatial_force_sum import SpatialForceSum
from locosoil.systems.scene.trunk_push import TrunkPush

GRAVITY = 9.81  # m/s^2, Table II
PAYLOAD_RADIUS = 0.03  # m
EXPLICIT_STEP_FRACTION = 0.5  # the explicit scheme's automatic step, as a fraction of its bound


@dataclasses.dataclass(frozen=True)
class StationInfo:
    """What MakeStation decided: the soil, its law and the step."""

    soil: SoilParameters  # or BekkerParameters
    law: SoilLaw  # or BekkerLaw
    time_step: float  # s
    scheme: str
    explicit_bound: float  # s, the explicit scheme's stability bound (for the record)
    foot_effective_mass: float  # kg, smallest 1 / W_kk of a foot in the standing pose
    reference_depth: float  # m, standing sinkage used for lambda's mapping
    ground: "StationGround" = None  # the scenario's ground map and soil patches; None: flat, one soil


@dataclasses.dataclass(frozen=True)
class StationGround:
    """The scene's ground (diagrams/scenario/ground.py, resolved): its shape and soil patches."""

    height_map: object  # models.ground.height_map.HeightMap, or None: flat at z = 0
    patches: object  # models.ground.soil_patches.SoilPatches
    soils: tuple  # each patch's SoilParameters (or BekkerParameters)
    laws: tuple  # and its law (SoilLaw or BekkerLaw)

    def soil_at(self, terrain, x: float, y: float):
        """The soil at (x, y): a patch's, or the scenario's `terrain` outside every patch."""
        k = int(self.patches.index(x, y))
        return terrain if k == 0 else self.soils[k - 1]


def _foot_effective_mass(geometry: RobotGeometry) -> float:
    from locosoil.models.robots.robot import LEG_NAMES, foot_frame_name
    from locosoil.systems.soil.soil_reference import foot_effective_masses

    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.0), builder)
    AddRobot(plant, geometry)
    plant.Finalize()
    feet = [plant.GetFrameByName(foot_frame_name(leg)) for leg in LEG_NAMES]
    return float(foot_effective_masses(plant, plant.CreateDefaultContext(), feet).min())


def _SpecMasses(robot) -> tuple:
    """(total mass (kg), smallest foot effective mass (kg)) of a robot spec's robot, standing."""
    from locosoil.models.robots.loader import FootPoints, StandingPlant
    from locosoil.systems.soil.soil_reference import foot_effective_masses

    plant, ctx, model = StandingPlant(robot)
    feet = [(leg[2].body_frame(), leg[3]) for leg in FootPoints(plant, robot, model)]
    mass = sum(plant.get_body(b).get_mass(ctx) for i in model.instances for b in plant.GetBodyIndices(i))
    return float(mass), float(foot_effective_masses(plant, ctx, feet).min())


def ResolveStation(scenario: Scenario, geometry: RobotGeometry | None = None, robot=None) -> StationInfo:
    """Soil, law and step of a scenario; refuses an explicit step beyond the stability bound.
    `robot`: a RobotSpec of another robot than the paper's (its mass and feet), or None.

    Raises:
        ParameterError: a bad soil field, or scenario.time_step beyond the explicit bound.
    """
    g = geometry or RobotGeometry()
    soil = ResolveSoil(scenario)
    mass, m_eff = _SpecMasses(robot) if robot is not None else (g.total_mass, None)
    ref_depth = soil.static_sinkage(mass * GRAVITY / 4.0)
    m_eff = m_eff if m_eff is not None else _foot_effective_mass(g)
    if is_bekker(soil):
        law = bekker_law.BekkerLaw.FromParameters(soil)
        bound = bekker_law.explicit_step_bound(law, m_eff)
    else:
        law = SoilLaw.FromParameters(soil, ref_depth)
        bound = explicit_step_bound(law, m_eff)
    h = scenario.time_step
    if scenario.soil_scheme == "explicit":
        if h is None:
            h = min(PAPER_TIME_STEP, _round_down(EXPLICIT_STEP_FRACTION * bound))
        elif h >= bound:
            raise ParameterError(
                f"time_step = {h!r} is out of range: the explicit soil on {soil.name} is stable only "
                f"below {bound:.3g} s (K h^2/m + 2 B h/m < 4, m = {m_eff:.3g} kg); "
                f"use a smaller step or soil_scheme: implicit"
            )
    elif h is None:
        h = PAPER_TIME_STEP
    ground = _ResolveGround(scenario, mass) if scenario.ground is not None else None
    return StationInfo(soil, law, float(h), scenario.soil_scheme, bound, m_eff, ref_depth, ground)


def _ResolveGround(scenario, mass) -> StationGround:
    from locosoil.diagrams.scenario.ground import ResolveGround

    height_map, patches, soils = ResolveGround(scenario.ground)
    laws = [bekker_law.BekkerLaw.FromParameters(s) if is_bekker(s)
            else SoilLaw.FromParameters(s, s.static_sinkage(mass * GRAVITY / 4.0)) for s in soils]
    return StationGround(height_map, patches, tuple(soils), tuple(laws))


def _PutDown(plant, info: StationInfo, legs):
    """The robot put down at each foot's static sinkage, on the ground's map and soils."""
    g = info.ground
    soils = [info.soil, *(g.soils if g else ())]
    laws = [info.law, *(g.laws if g else ())]

    def sinkage(k, load):
        return bekker_law.static_sinkage(laws[k], load) if is_bekker(soils[k]) else soils[k].static_sinkage(load)
    PutDownAtStaticSinkage(plant, sinkage, legs, g.height_map if g else None, g.patches.index if g else None)


def _round_down(h: float) -> float:
    """h rounded down to 2 significant digits (a readable step)."""
    if h <= 0 or not math.isfinite(h):
        return h
    e = math.floor(math.log10(h)) - 1
    return round(math.floor(h / 10**e) * 10**e, 12)


def MakeStation(scenario: Scenario, geometry: RobotGeometry | None = None, meshcat=None,
                soil_mobility_refresh_steps: int = MOBILITY_REFRESH_STEPS, soil_fixed_anchors=None,
                soil_use_kernel: bool = True, robot=None, allow_height_map: bool = False):
    """Builds the station Diagram for `scenario`.

    Args:
        scenario: the case (terrain, soil, step, initial pose).
        geometry: robot geometry (default: the URDF's, RobotGeometry()).
        meshcat: a Meshcat instance to draw into, or None.
        soil_mobility_refresh_steps: SoilContactForce's; 0 gives the exact scheme without
            mobility state, which `Linearize` needs (diagrams.builders.linearization.MakeAnalysisStation builds it so).
        soil_fixed_anchors: SoilContactForce's fixed_anchors (12), or None: with them the soil
            has no state and the station's only state is the plant's (also for `Linearize`).
        soil_use_kernel: SoilContactForce's use_kernel (False: the plain-Python reference path).
        robot: a RobotSpec (models/robots/spec.py) of another robot than the paper's: its plant
            from its URDF, standing with its feet on z = 0 (on a Bekker soil, put down at their
            static sinkage); None: the paper's.
        allow_height_map: whether the caller's controllers read a ground map's shape (every
            builder's do: stand, reach, walk, fetch, push); False refuses a `ground.height` in one
            line (soil patches on flat ground are any caller's).

    Returns:
        (diagram, info): the station Diagram named "station" (subsystems "plant", "scene_graph",
        "soil") and its StationInfo.
    """
    g = geometry or RobotGeometry()
    if robot is None and scenario.robot != DEFAULT_ROBOT:
        raise ParameterError(f"robot = {scenario.robot!r}: only stand, reach, walk and reproduce build another robot yet; "
                             f"allowed {DEFAULT_ROBOT} here")
    info = ResolveStation(scenario, g, robot)
    if info.ground is not None and info.ground.height_map is not None and not allow_height_map:
        raise ParameterError("ground.height with a station whose controllers assume flat ground: allowed "
                             "ground.patches only (a builder whose controllers read the map passes allow_height_map)")
    builder = DiagramBuilder()
    config = MultibodyPlantConfig(
        time_step=info.time_step,
        use_sampled_output_ports=False,  # outputs from the current state; needed to linearize
    )
    plant, scene_graph = AddMultibodyPlant(config, builder)
    plant.set_name("plant")
    scene_graph.set_name("scene_graph")
    bekker = is_bekker(info.soil)
    legs = None
    if robot is not None:
        model = AddRobotFromSpec(plant, robot)
        if scenario.payload > 0.0:
            AddPayload(plant, None, scenario.payload)
        plant.Finalize()
        legs = FootPoints(plant, robot, model)
        _CheckLegs(plant, robot, legs)
        _StandOnGround(plant, robot, model, scenario.initial_trunk_xyz)
    else:
        instance = AddRobot(plant, g, scenario.initial_trunk_xyz)
        if scenario.payload > 0.0:  # a point mass at the gripper's centre (the end-effector point)
            AddPayload(plant, instance, scenario.payload)  # the controllers' plant has none
        plant.Finalize()
    kernel_ground, other = None, None
    if info.ground is not None:
        if soil_fixed_anchors is not None or soil_mobility_refresh_steps != MOBILITY_REFRESH_STEPS or not soil_use_kernel:
            raise ParameterError("ground with a linearization or the reference soil path: the linearization is "
                                 "about flat ground so far; allowed no ground")
        g = info.ground
        mine = [law if is_bekker(s) == bekker else None for s, law in zip(g.soils, g.laws)]
        kernel_ground = KernelGround(g.height_map, g.patches, mine)
        if any(law is None for law in mine):  # patches of the other family: their own soil system
            theirs = [None if law is not None else g.laws[k] for k, law in enumerate(mine)]
            other = KernelGround(g.height_map, g.patches, theirs)
    if bekker:
        if soil_fixed_anchors is not None or soil_mobility_refresh_steps != MOBILITY_REFRESH_STEPS:
            raise ParameterError(f"terrain = {info.soil.name!r} is a bekker soil: its plastic footprints are a "
                                 "hysteresis with no linearization; allowed a spring-damper terrain")
        soil = builder.AddSystem(BekkerSoilForce(plant, info.law, info.time_step, info.scheme, legs=legs,
                                                 ground=kernel_ground))
    else:
        soil = builder.AddSystem(SoilContactForce(plant, info.law, info.time_step, info.scheme,
                                                  soil_mobility_refresh_steps, soil_fixed_anchors, soil_use_kernel,
                                                  legs, kernel_ground))
    if (bekker or info.ground is not None) and scenario.initial_trunk_xyz is None:
        _PutDown(plant, info, legs)
    soil.set_name("soil")
    builder.Connect(plant.get_state_output_port(), soil.GetInputPort("state"))
    # The soil's forces enter as generalized forces (J^T f, a state output of the soil: no Python
    # runs when the plant reads it); the plant's applied_spatial_force is the user's, plus the push.
    contact_state = soil.GetOutputPort("contact_state")
    footprints = soil.GetOutputPort("footprints") if bekker else None
    if other is None:
        builder.Connect(soil.GetOutputPort("generalized_forces"), plant.get_applied_generalized_force_input_port())
    else:
        contact_state, footprints = _AddPatchSoil(builder, plant, info, legs, other, soil, bekker)
    if scenario.push.impulse > 0.0:
        p = scenario.push
        push = builder.AddSystem(TrunkPush(plant, p.impulse, p.direction, p.time, p.duration))
        push.set_name("trunk_push")
        forces = builder.AddSystem(SpatialForceSum(2))
        forces.set_name("applied_force_sum")
        builder.Connect(push.GetOutputPort("spatial_forces"), forces.get_input_port(0))
        builder.ExportInput(forces.get_input_port(1), "applied_spatial_force")
        builder.Connect(forces.GetOutputPort("spatial_forces"), plant.get_applied_spatial_force_input_port())
    else:
        builder.ExportInput(plant.get_applied_spatial_force_input_port(), "applied_spatial_force")
    builder.ExportInput(plant.get_actuation_input_port(), "actuation")
    builder.ConnectInput("actuation", soil.GetInputPort("actuation"))
    if builder.HasSubsystemNamed("patch_soil"):
        builder.ConnectInput("actuation", builder.GetSubsystemByName("patch_soil").GetInputPort("actuation"))
    builder.ExportOutput(plant.get_state_output_port(), "state")
    builder.ExportOutput(contact_state, "contact_state")
    builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
    # For the IMU (realism): Drake's Accelerometer and Gyroscope read these (evaluated only then).
    builder.ExportOutput(plant.get_body_spatial_velocities_output_port(), "body_spatial_velocities")
    builder.ExportOutput(plant.get_body_spatial_accelerations_output_port(), "body_spatial_accelerations")
    if footprints is not None:
        builder.ExportOutput(footprints, "footprints")
    if meshcat is not None:
        from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams, Role

        params = MeshcatVisualizerParams(role=Role.kIllustration, publish_period=1 / 60)
        viz = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
        viz.set_name("meshcat_visualizer")
    diagram = builder.Build()
    diagram.set_name("station")
    return diagram, info


def _AddPatchSoil(builder, plant, info, legs, ground, soil, bekker):
    """The other soil family's system for a ground whose patches mix spring-damper and Bekker soils
    ("patch_soil": each serves its own family's regions, a foot on the other's is out of its soil),
    their generalized forces summed into the plant and their contact states into one. The two
    implicit solves are coupled only through the plant's step (each holds the other's forces out of
    its own step's prediction). Returns (contact_state port, footprints port)."""
    from pydrake.systems.primitives import Adder

    from locosoil.systems.soil.contact_state_sum import ContactStateSum

    if bekker:
        patch = SoilContactForce(plant, None, info.time_step, info.scheme, legs=legs, ground=ground)
    else:
        patch = BekkerSoilForce(plant, None, info.time_step, info.scheme, legs=legs, ground=ground)
    patch = builder.AddNamedSystem("patch_soil", patch)
    builder.Connect(plant.get_state_output_port(), patch.GetInputPort("state"))
    total = builder.AddNamedSystem("soil_force_sum", Adder(2, plant.num_velocities()))
    builder.Connect(soil.GetOutputPort("generalized_forces"), total.get_input_port(0))
    builder.Connect(patch.GetOutputPort("generalized_forces"), total.get_input_port(1))
    builder.Connect(total.get_output_port(), plant.get_applied_generalized_force_input_port())
    merged = builder.AddNamedSystem("contact_state_sum", ContactStateSum())
    builder.Connect(soil.GetOutputPort("contact_state"), merged.GetInputPort("contact_state_0"))
    builder.Connect(patch.GetOutputPort("contact_state"), merged.GetInputPort("contact_state_1"))
    bekker_system = soil if bekker else patch
    return merged.GetOutputPort("contact_state"), bekker_system.GetOutputPort("footprints")


def _CheckLegs(plant, robot, legs):
    """The spec's floating body is the plant's free base (q[0:7], v[0:6], as the soil kernels read
    it) and each leg's joints are its foot's chain to it: else one line naming the field."""
    from locosoil.systems.multibody.serial_leg import SerialLegChain

    body = legs[0][0]
    if not (body.is_floating_base_body() and body.floating_positions_start() == 0 and body.floating_velocities_start_in_v() == 0):
        free = [plant.get_body(b).name() for b in plant.GetFloatingBaseBodies()]
        raise ParameterError(f"robot {robot.name}: floating_body = {robot.floating_body!r} is not the URDF's free "
                             f"base: allowed {', '.join(free)}")
    for name, leg in zip(robot.legs.by_name(), legs):
        try:
            SerialLegChain(plant, *leg)
        except ValueError as e:
            raise ParameterError(f"robot {robot.name}: legs.{name}.joints = {leg[1]}: {e}") from None


def _StandOnGround(plant, robot, model, trunk_xyz):
    """The floating body's default pose: level, at (x, y) = 0 and the height that puts the mean of the
    feet's lowest points on z = 0 in the standing pose (all four, for a level stance), or at `trunk_xyz`."""
    from pydrake.math import RigidTransform

    from locosoil.models.robots.loader import StandingHeight

    body = plant.GetBodyByName(robot.floating_body)
    xyz = trunk_xyz if trunk_xyz is not None else (
        0.0, 0.0, StandingHeight(plant, plant.CreateDefaultContext(), robot, model))
    plant.SetDefaultFloatingBaseBodyPose(body, RigidTransform(np.asarray(xyz, float)))


def AddPayload(plant, instance, mass: float):
    """Welds a payload of `mass` kg to the gripper, centred on the end-effector point (before
    Finalize): a solid sphere of radius 3 cm, the unknown payload of the robustness protocol.
    It adds no degree of freedom. `instance`: the model instance of the end-effector frame (None:
    the plant's one frame of that name)."""
    from pydrake.math import RigidTransform
    from pydrake.multibody.tree import SpatialInertia

    ee = plant.GetFrameByName(END_EFFECTOR, instance) if instance is not None else plant.GetFrameByName(END_EFFECTOR)
    body = plant.AddRigidBody("payload", ee.model_instance(), SpatialInertia.SolidSphereWithMass(mass, PAYLOAD_RADIUS))
    plant.WeldFrames(ee, body.body_frame(), RigidTransform())
    return body


def AddLoggers(builder, ports: dict, period: float, slow_ports: dict = None, slow_period: float = None):
    """A VectorLogSink per output port, named "<name>_logger"; returns them by name.

    Args:
        ports: name -> OutputPort, logged every `period` (s).
        slow_ports: name -> OutputPort, logged every `slow_period` (s) (e.g. controller outputs).
    """
    loggers = {}
    for group, p in ((ports, period), (slow_ports or {}, slow_period)):
        for name, port in group.items():
            loggers[name] = LogVectorOutput(port, builder, p)
            loggers[name].set_name(f"{name}_logger")
    return loggers
