"""The catalogues: `locosoil terrains` (both soil catalogues) and `locosoil robots` (each robot spec
with its mass, degrees of freedom, standing height, arm reach, source and license; a user's spec
file is checked against its URDF the same way), printed or written as JSON (no provenance: a
catalogue, not an outcome)."""

import dataclasses
import json

from locosoil.diagrams.cli.commands import _write_json
from locosoil.models.robots.loader import RobotFacts
from locosoil.models.robots.spec import BuiltinRobotNames, LoadRobotSpec
from locosoil.models.soils.terrains import TERRAIN_NAMES, terrain_row


def WriteCatalogue(path: str, payload: dict):
    """A catalogue (not an outcome: no provenance) as JSON to `path`, or to stdout for '-'."""
    if path == "-":
        print(json.dumps(payload, indent=2))
    else:
        _write_json(path, payload, provenance=False)
        print(f"wrote {path}")


def cmd_terrains(args):
    from locosoil.models.soils.bekker import BEKKER_NAMES, bekker_row, bekker_terrain
    from locosoil.models.soils.terrains import terrain

    if args.json:
        payload = {"spring_damper": {n: dataclasses.asdict(terrain(n)) | {"source": "paper Table I"}
                                     for n in TERRAIN_NAMES},
                   "bekker": {n: dataclasses.asdict(bekker_terrain(n)) for n in BEKKER_NAMES},
                   "units": {"K_N": "N/m^n", "B_N": "N s/m", "K_H": "N/m", "B_H": "N s/m", "k_c": "N/m^(n+1)",
                             "k_phi": "N/m^(n+2)", "c": "Pa", "phi": "deg", "K_e": "Pa/m", "R": "Pa s/m",
                             "K_shear": "m", "foot_radius": "m"}}
        WriteCatalogue(args.json, payload)
        return 0
    print("spring-damper soils (the paper's Table I; eq. 3, --terrain NAME):")
    print(f"{'terrain':<14}{'E (kN/m^2)':>18}{'K_N (N/m)':>12}{'B_N (N s/m)':>13}{'K_H (N/m)':>12}{'B_H (N s/m)':>13}")
    for name in TERRAIN_NAMES:
        r = terrain_row(name)
        e = r["youngs_modulus_min_kN_m2"]
        if r["youngs_modulus_max_kN_m2"] != e:
            e = f"{e}-{r['youngs_modulus_max_kN_m2']}"
        print(f"{name:<14}{e:>18}{float(r['K_N']):>12.3g}{float(r['B_N']):>13.3g}"
              f"{float(r['K_H']):>12.3g}{float(r['B_H']):>13.3g}")
    print("\nbekker soils (Bekker-Wong pressure-sinkage, plastic footprints, Janosi-Hanamoto shear; "
          "--terrain NAME):")
    print(f"{'terrain':<13}{'n':>5}{'k_c (kN/m^(n+1))':>18}{'k_phi (kN/m^(n+2))':>20}{'c (kPa)':>9}"
          f"{'phi (deg)':>10}{'K_e (Pa/m)':>11}{'R (Pa s/m)':>11}{'K (m)':>7}  source")
    for name in BEKKER_NAMES:
        r = bekker_row(name)
        print(f"{name:<13}{float(r['n']):>5g}{float(r['k_c_kN']):>18g}{float(r['k_phi_kN']):>20g}"
              f"{float(r['c_kPa']):>9g}{float(r['phi_deg']):>10g}{float(r['K_e']):>11.3g}{float(r['R']):>11.3g}"
              f"{float(r['K_shear']):>7g}  {r['source']}")
    print("bekker pad radius (Bekker's b): 0.05 m by default (soil: {foot_radius: ...})")
    return 0


def cmd_robots(args):
    names = args.robot or BuiltinRobotNames()
    facts = [RobotFacts(LoadRobotSpec(n)) for n in names]
    if args.json:
        payload = {"robots": facts, "units": {"mass_kg": "kg", "standing_height_m": "m", "arm_reach_m": "m",
                                              "gripper_rpy_deg": "deg, roll pitch yaw (Drake's RollPitchYaw)"}}
        WriteCatalogue(args.json, payload)
        return 0
    print(f"{'robot':<10}{'mass (kg)':>10}{'DoF':>5}{'legs+arm':>10}{'stand (m)':>11}{'reach (m)':>11}"
          f"{'gripper rpy (deg)':>24}  source; license")
    for f in facts:
        joints = f"{f['leg_joints']}+{f['arm_joints']}" + (f"+{f['locked_joints']}L" if f["locked_joints"] else "")
        rpy = " ".join(f"{a:.2f}" for a in f["gripper_rpy_deg"])
        print(f"{f['name']:<10}{f['mass_kg']:>10.2f}{f['dof']:>5}{joints:>10}{f['standing_height_m']:>11.3f}"
              f"{f['arm_reach_m']:>11.3f}{rpy:>24}  {f['source']}; {f['license']}")
    print("DoF: the floating base's 6 and every joint's; L: locked (a gripper held); stand: the floating body "
          "above flat ground in the standing pose; reach: the arm's first joint to the end effector, at most; "
          "gripper rpy: its standing orientation (--target-rpy)")
    for f in facts:  # what a spec needs beyond the gain rule, with why (the spec's gain_overrides)
        g = f["gain_overrides"]
        if g is not None:
            factors = ", ".join(f"{k} x {v:g}" for k, v in g.items() if k != "reason")
            print(f"{f['name']} gain overrides: {factors}. {g['reason']}")
    return 0
