"""The scenario's robot (`scenario.robot`: a built-in name or a spec file): its RobotSpec, its sizes,
its arm's workspace, and the controller and walk settings the gain rule gives it
(systems/control/gain_rule.py). The paper's robot is `None` here: it is built from RobotGeometry,
with the settings as given.

What another robot's loops are not built for yet (`RefuseForSpecRobot`) is bad input, one line.
"""

import dataclasses
import math

import numpy as np

from locosoil.models.errors import ParameterError
from locosoil.models.robots.robot import RobotGeometry
from locosoil.models.robots.spec import DEFAULT_ROBOT

_BUILT = {}  # per spec (by its fields, so an edited spec is built anew): its StandingArm and sizes


def ScenarioRobot(scenario):
    """The scenario's RobotSpec, or None for the paper's robot (built from RobotGeometry)."""
    if scenario.robot == DEFAULT_ROBOT:
        return None
    from locosoil.models.robots.spec import LoadRobotSpec

    return LoadRobotSpec(scenario.robot)


def RobotArm(robot, model_error=None):
    """The robot spec's StandingArm (models/robots/workspace.py: its shoulder, reach, inverse
    kinematics); `model_error` (ControllerModelError's): the controllers' perturbed model of it."""
    from locosoil.models.robots.workspace import StandingArm

    key = ("arm", repr(robot), model_error)
    if key not in _BUILT:
        _BUILT[key] = StandingArm(robot, model_error)
    return _BUILT[key]


def ControllerModelError(scenario):
    """(seed, mass, com, length) of the controllers' model error of a spec robot under the
    scenario's realism (models.robots.urdf_text.PerturbUrdf's numbers), or None (no model error)."""
    r = scenario.realism
    return (scenario.random_seed, r.model.mass, r.model.com, r.model.length) if r.on("model_error") else None


def RobotGripperRpy(robot) -> list:
    """The gripper's standing orientation (roll, pitch, yaw, deg; models.robots.loader.GripperRpy) of
    a robot spec, or of the paper robot's own spec (None): the orientation a hold or carry keeps."""
    from locosoil.models.robots.loader import GripperRpy
    from locosoil.models.robots.spec import LoadRobotSpec

    arm = RobotArm(robot if robot is not None else LoadRobotSpec(DEFAULT_ROBOT))
    return GripperRpy(arm.plant, arm.context)


def RobotSizes(robot) -> tuple:
    """(RobotScales (models.robots.loader: mass, leg length, arm mass, arm reach), standing height (m))
    of a robot spec."""
    key = ("sizes", repr(robot))
    if key not in _BUILT:
        from locosoil.models.robots.loader import RobotScales, StandingPlant

        plant, ctx, model = StandingPlant(robot)
        _BUILT[key] = (RobotScales(plant, ctx, robot, model), RobotArm(robot).height)
    return _BUILT[key]


def RobotFallHeight(robot, paper_fall_height: float) -> float:
    """The trunk height (m) below which a run has fallen: the paper robot's `paper_fall_height`, the
    same share of the standing height for another robot."""
    if robot is None:
        return paper_fall_height
    return paper_fall_height * RobotSizes(robot)[1] / RobotGeometry().stand_height


def FroudeSpeedScale(robot) -> float:
    """sqrt(l / l_paper): the paper robot's speeds on another robot of leg length l, at the same
    Froude number (the gait's period scales alike, systems/locomotion/walk_gains.py); 1 for None."""
    if robot is None:
        return 1.0
    from locosoil.models.robots.robot import PAPER_SCALES

    return math.sqrt(RobotSizes(robot)[0]["leg_length"] / PAPER_SCALES["leg_length"])


def RobotConfig(scenario, robot):
    """The scenario's controller settings for its robot: the paper robot's as they are; another
    robot's by the gain rule from its sizes."""
    if robot is None:
        return scenario.controller
    from locosoil.systems.control.gain_rule import ScaledControllerConfig

    return ScaledControllerConfig(scenario.controller, RobotSizes(robot)[0])


def RobotWalk(scenario, walk):
    """(robot spec or None, controller settings, walk settings) of a walk (diagrams.builders.walking.
    WalkSettings) by the scenario's robot: the paper robot's as given; another's by the gain rule."""
    robot = ScenarioRobot(scenario)
    if robot is None:
        return None, scenario.controller, walk
    from locosoil.systems.locomotion.walk_gains import ScaledStepTrigger, ScaledWalkParts

    RefuseForSpecRobot(scenario, robot)
    scales, height = RobotSizes(robot)
    gait, swing, impedance, f_max = ScaledWalkParts(walk.gait, walk.swing, walk.impedance, walk.f_max, scales, height)
    if impedance is not None and robot.gain_overrides is not None:  # the spec's override, with its reason
        k = robot.gain_overrides.arm_impedance
        impedance = dataclasses.replace(impedance, kp=impedance.kp * k, kd=impedance.kd * k)
    trigger = ScaledStepTrigger(walk.step_trigger, height, RobotGeometry().stand_height)
    return robot, RobotConfig(scenario, robot), dataclasses.replace(walk, gait=gait, swing=swing, impedance=impedance,
                                                                    f_max=f_max, step_trigger=trigger)


def RefuseForSpecRobot(scenario, robot):
    """What another robot's loops do not have yet, as bad input (one line)."""
    if len(robot.arm.joints) != 6:
        raise ParameterError(f"robot {robot.name}: arm.joints has {len(robot.arm.joints)} joints: the arm's "
                             "controllers take 6 so far (a 7-joint arm's spec loads and stands); allowed 6")
    if scenario.ground is not None and scenario.ground.height is not None:
        raise ParameterError(f"ground.height with robot {robot.name!r}: a height map is built for the paper's robot "
                             "only so far; allowed ground.patches on flat ground")


def RobotDefaultTarget(robot, paper_target) -> np.ndarray:
    """The default target of a robot spec's reach: the paper robot's `paper_target` (m) moved into
    this arm's workspace (models.robots.workspace.ScaledTargets)."""
    from locosoil.models.robots.workspace import ScaledTargets

    g = RobotGeometry()
    return ScaledTargets(RobotArm(robot), [paper_target], g.shoulder_position_standing(), g.arm_reach)[0]


def check_reachable(target, geometry: RobotGeometry = RobotGeometry()):
    """Raises ParameterError when the target is outside the paper robot arm's workspace from its standing
    pose (farther than 95 % of the stretched arm, or closer than 0.2 m to the shoulder)."""
    shoulder = geometry.shoulder_position_standing()
    dist = float(np.linalg.norm(np.asarray(target, float) - shoulder))
    reach = geometry.arm_reach
    if not (0.2 <= dist <= 0.95 * reach):
        raise ParameterError(
            f"target = {list(target)} is unreachable: {dist:.3f} m from the shoulder at "
            f"{np.round(shoulder, 4).tolist()}; allowed 0.2 to {0.95 * reach:.3f} m (95 % of the reach)"
        )
