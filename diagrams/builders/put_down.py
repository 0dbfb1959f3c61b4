"""The put-down: the robot's default pose standing at each foot's static sinkage, so that a
simulation starts at rest instead of dropping onto the soil (a plastic soil would remember the
drop's peak; a slope would make it slide while it settles).

`PutDownAtStaticSinkage` moves the finalized plant's default floating-base pose (height, roll,
pitch) so that each foot stands at the closed-form sinkage of its own load in the static balance
(least-norm foot forces) of the pose found: PUT_DOWN_ITERATIONS rounds of (the loads of the pose,
the pose of those loads' sinkage). On a ground map the sinkage is along the surface normal under
the foot (its contact point is the foot sphere's point along the normal, as the soil kernels take
it) and the load is the force's normal component; the trunk lies in the plane of the ground under
the default feet, and each leg's joints (the default positions) put its foot under its hip as on
flat ground (the legs along gravity, as the walking controllers place them) at that sinkage.
"""

import numpy as np

from locosoil.models.robots.robot import LEG_NAMES, floating_body, foot_frame_name
from locosoil.systems.control.joint_pd_controller import StaticBalance

# Rounds of (the static loads at the pose, the pose at those loads' sinkage): the pitch the
# put-down gives moves the loads between the feet. Measured, the settled sinkage against the closed
# form of each foot's load: one round (the loads of the unpitched pose) 1.0e-2 for Go2 + Z1 on dry
# sand, 3.9e-3 for the paper robot; three rounds 4.1e-5 and 3.1e-5.
PUT_DOWN_ITERATIONS = 3
GAUSS_NEWTON_STEPS = 4  # per round; the residual is nearly linear in (dz, roll, pitch)


def PutDownAtStaticSinkage(plant, sinkage, legs=None, height_map=None, soil_of=None) -> np.ndarray:
    """Moves the default trunk pose onto the ground at the feet's static sinkage; returns the
    sinkages (m, LEG_NAMES order: the last round's targets).

    Args:
        plant: the finalized plant.
        sinkage: (soil index, normal load (N)) -> the closed-form static sinkage (m) of that soil.
        legs: another robot's (SoilContactForce's `legs`), the contact at each foot's sphere; None:
            the paper's (point feet).
        height_map: the ground's HeightMap, or None: flat at z = 0.
        soil_of: (x, y) -> the soil index there (SoilPatches.index), or None: soil 0 everywhere.
    """
    from pydrake.math import RigidTransform, RollPitchYaw

    ctx = plant.CreateDefaultContext()
    if legs is None:
        trunk = floating_body(plant)
        feet = [(plant.GetFrameByName(foot_frame_name(leg)), np.zeros(3), 0.0) for leg in LEG_NAMES]
    else:
        trunk = legs[0][0]
        feet = [(leg[2].body_frame(), np.asarray(leg[3], float), leg[4]) for leg in legs]
    X0 = plant.GetFreeBodyPose(ctx, trunk)

    def ground(x, y):
        if height_map is None:
            return 0.0, np.array([0.0, 0.0, 1.0])
        return float(height_map.height(x, y)), height_map.normal(x, y)

    def centres(X):
        plant.SetFreeBodyPose(ctx, trunk, X)
        return [plant.CalcPointsPositions(ctx, f, p, plant.world_frame())[:, 0] for f, p, _ in feet]

    if height_map is not None:  # start in the plane of the ground under the default feet
        C = np.array(centres(X0))
        Z = np.array([ground(c[0], c[1])[0] for c in C])
        A = np.column_stack([C[:, 0], C[:, 1], np.ones(len(C))])
        a, b, _ = np.linalg.lstsq(A, Z, rcond=None)[0]
        n = np.array([-a, -b, 1.0]) / np.linalg.norm([-a, -b, 1.0])
        R = _KeepHeading(n)
        p = X0.translation() + [0.0, 0.0, float(np.mean(Z))]
        X0 = RigidTransform(R @ X0.rotation(), p)

    def residual(u, target):  # u = (dz, roll, pitch), about X0
        X = RigidTransform(RollPitchYaw(u[1], u[2], 0.0).ToRotationMatrix() @ X0.rotation(),
                           X0.translation() + [0.0, 0.0, u[0]])
        r = []
        for c, (_, _, rho), t in zip(centres(X), feet, target):
            z, n = ground(c[0], c[1])
            pc = c - rho * n  # the sphere's point along the normal
            r.append(n @ (pc - [c[0], c[1], z]) + t)
        return np.array(r), X

    u, target = np.zeros(3), np.zeros(4)
    placed = None  # on a map: each foot's (x, y) under its hip, as on flat ground
    for _ in range(PUT_DOWN_ITERATIONS):  # the loads of the pose found, then the pose of those loads
        _, X = residual(u, target)
        plant.SetFreeBodyPose(ctx, trunk, X)
        _, F = StaticBalance(plant, ctx, [(f, p) for f, p, _ in feet])
        target = []
        for c, f in zip(centres(X), F):
            _, n = ground(c[0], c[1])
            k = 0 if soil_of is None else int(soil_of(c[0], c[1]))
            target.append(sinkage(k, max(float(f @ n), 0.0)))
        target = np.array(target)
        if height_map is not None:  # the trunk stays in the ground's plane; the legs reach the ground
            placed = placed if placed is not None else _UnderHips(plant, ctx, trunk, X, feet, legs)
            _ReachGround(plant, ctx, feet, legs, placed, target, ground)
            continue
        for _ in range(GAUSS_NEWTON_STEPS):
            r, X = residual(u, target)
            J = np.column_stack([(residual(u + 1e-6 * e, target)[0] - r) / 1e-6 for e in np.eye(3)])
            u -= np.linalg.lstsq(J, r, rcond=None)[0]
    _, X = residual(u, target)
    plant.SetDefaultFloatingBaseBodyPose(trunk, X)
    if placed is not None:
        for joint in _LegJoints(plant, legs):
            joint.set_default_angle(float(plant.GetPositions(ctx)[joint.position_start()]))
    return target


def _LegJoints(plant, legs):
    from locosoil.systems.multibody.serial_leg import RobotLegs

    return [plant.GetJointByName(name) for leg in (legs or RobotLegs(plant)) for name in leg[1]]


def _UnderHips(plant, ctx, trunk, X, feet, legs) -> list:
    """Each foot's world (x, y) on the trunk pose X (tilted with the ground) with the leg hanging
    under its hip as it stands on flat ground: the flat stance's hip-to-foot offset, level, added
    to the hip's (x, y) (so the legs stand along gravity, the centre of mass over the feet, as they
    walk; legs perpendicular to a 15 deg slope put it 0.19 m downhill of them)."""
    from pydrake.math import RigidTransform, RotationMatrix

    level = RigidTransform(RotationMatrix(), X.translation())
    out = []
    for (frame, p, _), joint in zip(feet, [j[0] for j in _Chunks(_LegJoints(plant, legs), 3)]):
        hip = joint.frame_on_parent()
        xy = []
        for pose in (level, X):
            plant.SetFreeBodyPose(ctx, trunk, pose)
            xy.append((plant.CalcPointsPositions(ctx, frame, p, plant.world_frame())[:, 0],
                       hip.CalcPoseInWorld(ctx).translation()))
        (foot_flat, hip_flat), (_, hip_X) = xy
        out.append(hip_X[0:2] + (foot_flat - hip_flat)[0:2])
    plant.SetFreeBodyPose(ctx, trunk, X)
    return out


def _Chunks(items, n):
    return [items[i:i + n] for i in range(0, len(items), n)]


def _ReachGround(plant, ctx, feet, legs, placed, target, ground):
    """Each leg's three joints (Newton's method in ctx) that put its foot at `placed` (x, y) with its
    contact point `target` (m) below the ground along the normal."""
    joints = _Chunks(_LegJoints(plant, legs), 3)
    for (frame, p, rho), leg_joints, xy, t in zip(feet, joints, placed, target):
        idx = [j.position_start() for j in leg_joints]

        def r(q):
            x = plant.GetPositions(ctx)
            x[idx] = q
            plant.SetPositions(ctx, x)
            c = plant.CalcPointsPositions(ctx, frame, p, plant.world_frame())[:, 0]
            z, n = ground(c[0], c[1])
            return np.array([c[0] - xy[0], c[1] - xy[1], n @ (c - rho * n - [c[0], c[1], z]) + t])

        q = plant.GetPositions(ctx)[idx]
        for _ in range(12):
            f = r(q)
            if np.abs(f).max() < 1e-12:
                break
            J = np.column_stack([(r(q + 1e-7 * e) - f) / 1e-7 for e in np.eye(3)])
            q = q - np.linalg.solve(J, f)
        r(q)


def _KeepHeading(n):
    """The rotation that tilts world z onto n about the horizontal axis e_z x n (no yaw)."""
    from pydrake.common.eigen_geometry import AngleAxis
    from pydrake.math import RotationMatrix

    axis = np.cross([0.0, 0.0, 1.0], n)
    s = np.linalg.norm(axis)
    if s < 1e-15:
        return RotationMatrix()
    return RotationMatrix(AngleAxis(float(np.arctan2(s, n[2])), axis / s))
