"""The paper's Table III protocol as cases: named YAML scenarios and seeded random targets.

`TableIIICases()` reads the 12 named scenarios of `scenarios/table_III.yaml` (gravel, sand,
compact clay, loose clay x the paper's three targets), each with the paper's result beside it.
`RandomTargets(count, seed)` draws targets "randomly located in the arm's workspace" (the paper's
words) from the region its own twelve targets span; `RandomCases` makes cases of them per terrain.
Every case runs the scenario's default controller settings (ControllerConfig()): nothing here is tuned per soil.
"""

import dataclasses
import math
from typing import List, Optional

import numpy as np
from pydrake.common.yaml import yaml_load

from locosoil.diagrams.scenario.robot import check_reachable
from locosoil.diagrams.scenario.schema import SCENARIOS_DIR, LoadScenario, Scenario
from locosoil.models.robots.robot import ArmInverseKinematics, RobotGeometry
from locosoil.models.errors import ParameterError
from locosoil.models.soils.terrains import SOFT_TERRAINS, PaperTableIII

TABLE_III_FILE = SCENARIOS_DIR / "table_III.yaml"
CASE_DURATION = 5.0  # s; every Table III case has settled (within 5 mm) by 1.4 s

# The workspace region random targets are drawn from, in spherical coordinates about the shoulder
# of the standing pose: the paper's twelve targets lie at 1.05-1.23 m, azimuth -20..15 deg and
# elevation 12-23 deg; the region is that, rounded outwards.
TARGET_DISTANCE = (1.0, 1.25)  # m
TARGET_AZIMUTH_DEG = (-20.0, 20.0)  # about z, from the x axis
TARGET_ELEVATION_DEG = (10.0, 25.0)  # above the shoulder's horizontal plane


@dataclasses.dataclass
class ReachCase:
    """One case of a reproduction: a name, its scenario and, for Table III rows, the paper's row."""

    name: str
    scenario: Scenario
    paper_ee: Optional[List[float]] = None  # m, the paper's final end-effector position
    paper_error: Optional[List[float]] = None  # m, the paper's absolute error per axis
    task: Optional[str] = None  # a loco-manipulation case's task (diagrams.experiments.loco_suite), None for a reach


def TableIIICaseNames() -> List[str]:
    """The scenario names of table_III.yaml, in file order (gravel_1 ... loose_clay_3)."""
    return list(yaml_load(filename=str(TABLE_III_FILE)).keys())


def TableIIICases(defaults: Optional[Scenario] = None) -> List[ReachCase]:
    """The paper's 12 cases, each loaded with LoadScenario from table_III.yaml.

    Args:
        defaults: fields the file leaves unset (e.g. a shorter duration); default Scenario().
    """
    paper = {f"{c.terrain}_{c.case}": c for c in PaperTableIII()}
    cases = []
    for name in TableIIICaseNames():
        s = LoadScenario(str(TABLE_III_FILE), name, defaults=defaults)
        p = paper[name]
        if s.terrain != p.terrain or not np.allclose(s.target, p.target, atol=0, rtol=0):
            raise ParameterError(f"{TABLE_III_FILE.name}: {name} differs from the paper's Table III row")
        cases.append(ReachCase(name, s, list(p.ee), list(p.error)))
    return cases


def CaseOneTarget(terrain_name: str) -> list:
    """The paper's case-1 target on a terrain (m, world); sand's for a terrain Table III lacks
    (concrete, a YAML soil)."""
    rows = {c.terrain: c for c in PaperTableIII() if c.case == 1}
    return list(rows.get(terrain_name, rows["sand"]).target)


def RandomTargets(count: int, seed: int, geometry: RobotGeometry = RobotGeometry()) -> np.ndarray:
    """`count` targets (count x 3, m, world) drawn uniformly by volume from the workspace region
    above, each checked reachable (check_reachable) and with an arm IK solution.

    The same (count, seed) gives the same targets; a larger count extends a smaller one's list.
    """
    if count < 0:
        raise ParameterError(f"random_targets = {count} is out of range: allowed an integer >= 0")
    rng = np.random.default_rng(seed)
    S = geometry.shoulder_position_standing()
    out = []
    r0, r1 = TARGET_DISTANCE
    az0, az1 = np.radians(TARGET_AZIMUTH_DEG)
    s0, s1 = np.sin(np.radians(TARGET_ELEVATION_DEG))
    while len(out) < count:
        u = rng.random(3)
        r = (r0**3 + u[0] * (r1**3 - r0**3)) ** (1.0 / 3.0)  # uniform by volume
        az = az0 + u[1] * (az1 - az0)
        el = math.asin(s0 + u[2] * (s1 - s0))
        p = S + r * np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
        try:
            check_reachable(p, geometry)
            ArmInverseKinematics(p, geometry)
        except (ParameterError, ValueError):
            continue
        out.append(np.round(p, 4))
    return np.array(out).reshape(count, 3)


def RandomCases(count: int, seed: int, terrains=SOFT_TERRAINS, defaults: Optional[Scenario] = None):
    """`count` random-target cases per terrain, named `<terrain>_r<k>` (k from 1); the targets
    are the same on every terrain so that terrains compare case by case."""
    targets = RandomTargets(count, seed)
    base = defaults if defaults is not None else Scenario(duration=CASE_DURATION)
    cases = []
    for t in terrains:
        for k, p in enumerate(targets, start=1):
            s = dataclasses.replace(base, terrain=t, target=p.tolist(), random_seed=seed)
            cases.append(ReachCase(f"{t}_r{k}", s))
    return cases


# ---- another robot's Table-III-style suite (issue 22) -------------------------------------------
def RobotSuiteFile(name: str):
    """scenarios/table_III_<name>.yaml: a built-in robot's suite, as RobotSuiteText writes it."""
    return SCENARIOS_DIR / f"table_III_{name}.yaml"


def RobotSuiteTargets(spec) -> dict:
    """Case name -> (terrain, target (m, world)) of a robot spec's Table-III-style suite: the
    paper's twelve cases, each target's offset from the paper robot's standing shoulder scaled by
    the ratio of the arms' reaches and laid from this robot's standing shoulder
    (models.robots.workspace.ScaledTargets), rounded to 0.1 mm; each one checked by the arm's
    inverse kinematics (ParameterError if one is out of reach)."""
    from locosoil.diagrams.scenario.robot import RobotArm
    from locosoil.models.robots.workspace import ScaledTargets

    g = RobotGeometry()
    arm = RobotArm(spec)
    rows = list(PaperTableIII())
    targets = np.round(ScaledTargets(arm, [c.target for c in rows], g.shoulder_position_standing(), g.arm_reach), 4)
    out = {}
    for c, p in zip(rows, targets):
        name = f"{c.terrain}_{c.case}"
        arm.check_reachable(p, field=f"{name}.target")
        out[name] = (c.terrain, [float(x) for x in p])
    return out


def RobotSuiteText(spec) -> str:
    """The YAML text of a robot spec's suite (RobotSuiteTargets), loadable with LoadScenario."""
    lines = [f"# The Table-III-style protocol of robot {spec.name}: four soft terrains x three targets, one",
             "# controller configuration for all (the gain rule's, systems/control/gain_rule.py). The targets are",
             "# the paper's twelve moved into this arm's workspace: each one's offset from the paper robot's",
             "# standing shoulder, scaled by the ratio of the arms' reaches, from this robot's standing shoulder",
             "# (diagrams.experiments.table_iii.RobotSuiteTargets wrote this file; a test keeps the two equal).", ""]
    for name, (terrain, p) in RobotSuiteTargets(spec).items():
        lines += [f"{name}:", f"  robot: {spec.name}", f"  terrain: {terrain}",
                  f"  target: [{p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}]", f"  duration: {CASE_DURATION:g}", ""]
    return "\n".join(lines)


def RobotTableIIICases(robot: str, defaults: Optional[Scenario] = None) -> List[ReachCase]:
    """A robot's Table-III-style cases: a built-in robot's from its suite file, a spec file's
    generated by the same rule (RobotSuiteTargets); `robot` a built-in name or a spec file."""
    from locosoil.models.robots.spec import BuiltinRobotNames, LoadRobotSpec

    spec = LoadRobotSpec(robot)
    base = defaults if defaults is not None else Scenario(duration=CASE_DURATION)
    if robot in BuiltinRobotNames():
        path = RobotSuiteFile(robot)
        return [ReachCase(n, LoadScenario(str(path), n, defaults=base)) for n in yaml_load(filename=str(path))]
    return [ReachCase(n, dataclasses.replace(base, robot=robot, terrain=t, target=p, duration=CASE_DURATION))
            for n, (t, p) in RobotSuiteTargets(spec).items()]


def RobotReproductionCases(robot: str, suite: str, random_targets: int, defaults: Scenario, duration) -> List[ReachCase]:
    """`reproduce --robot R`'s cases: R's Table-III-style suite (RobotTableIIICases on `defaults`,
    its realism and seed, each case `duration` s; None: CASE_DURATION) and, with `suite` loco or
    all, its loco suite (loco_suite.LocoCases, the ideal robot, as the paper robot's); ParameterError
    for what another robot's reproduction does not have yet (random targets)."""
    if random_targets != 0:
        raise ParameterError(f"--random-targets = {random_targets!r} with --robot {robot}: another robot's "
                             "reproduction is its Table-III-style suite and loco suite so far; allowed --random-targets 0")
    cases = []
    if suite != "loco":
        cases = RobotTableIIICases(robot, dataclasses.replace(
            defaults, duration=duration if duration is not None else CASE_DURATION))
        if duration is not None:
            cases = [dataclasses.replace(c, scenario=dataclasses.replace(c.scenario, duration=duration)) for c in cases]
    if suite != "table3":
        from locosoil.diagrams.experiments.loco_suite import LocoCases

        cases = LocoCases(robot=robot) + cases  # the longer runs first: the pool ends together
    return cases


def main():
    """Writes the built-in robots' suite files (all but the paper's: table_III.yaml is the paper's)."""
    from locosoil.models.robots.spec import DEFAULT_ROBOT, BuiltinRobotNames, LoadRobotSpec

    for name in BuiltinRobotNames():
        if name != DEFAULT_ROBOT:
            RobotSuiteFile(name).write_text(RobotSuiteText(LoadRobotSpec(name)))
            print(f"wrote {RobotSuiteFile(name)}")


if __name__ == "__main__":
    main()
