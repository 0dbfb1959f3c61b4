"""`locosoil robots`: each robot spec with its mass, degrees of freedom, standing height, arm reach,
source and license (models/robots/spec.py, models/robots/loader.py); a user's spec file is checked
against its URDF the same way."""

from locosoil.models.robots.loader import RobotFacts
from locosoil.models.robots.spec import BuiltinRobotNames, LoadRobotSpec


def cmd_robots(args):
    from locosoil.diagrams.cli.commands import WriteCatalogue

    names = args.robot or BuiltinRobotNames()
    facts = [RobotFacts(LoadRobotSpec(n)) for n in names]
    if args.json:
        payload = {"robots": facts, "units": {"mass_kg": "kg", "standing_height_m": "m", "arm_reach_m": "m"}}
        WriteCatalogue(args.json, payload)
        return 0
    print(f"{'robot':<10}{'mass (kg)':>10}{'DoF':>5}{'legs+arm':>10}{'stand (m)':>11}{'reach (m)':>11}  source; license")
    for f in facts:
        joints = f"{f['leg_joints']}+{f['arm_joints']}" + (f"+{f['locked_joints']}L" if f["locked_joints"] else "")
        print(f"{f['name']:<10}{f['mass_kg']:>10.2f}{f['dof']:>5}{joints:>10}{f['standing_height_m']:>11.3f}"
              f"{f['arm_reach_m']:>11.3f}  {f['source']}; {f['license']}")
    print("DoF: the floating base's 6 and every joint's; L: locked (a gripper held); stand: the floating body "
          "above flat ground in the standing pose; reach: the arm's first joint to the end effector, at most")
    return 0
