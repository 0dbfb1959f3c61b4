"""A self-contained Meshcat HTML replay of one logged run (`meshcat.StaticHtml()`).

The replay is drawn from the log, after the run: the simulation does not carry a visualizer, and
a replay costs one kinematics pass per frame. The page holds the robot (the URDF's illustration
geometry), the ground coloured by terrain (on a ground map: a mesh of the map, each vertex
coloured by the soil there, GROUND_MESH_STEP between vertices), the target (green sphere) and the
end-effector path (a line); it plays offline (no external scripts).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

REPLAY_FPS = 30.0  # frames per second of the recording
GROUND_SIZE = (3.0, 2.0, 0.02)  # m, a thin box whose top face is z = 0
GROUND_COLOUR = {
    "gravel": (0.55, 0.55, 0.52, 1.0),
    "sand": (0.86, 0.76, 0.52, 1.0),
    "compact_clay": (0.62, 0.42, 0.30, 1.0),
    "loose_clay": (0.72, 0.52, 0.38, 1.0),
    "concrete": (0.75, 0.75, 0.75, 1.0),
}
DEFAULT_GROUND_COLOUR = (0.6, 0.6, 0.6, 1.0)
BEKKER_COLOUR = {"dry_sand": (0.93, 0.85, 0.62, 1.0), "sandy_loam": (0.66, 0.5, 0.33, 1.0),
                 "clayey_soil": (0.55, 0.38, 0.27, 1.0), "lete_sand": (0.9, 0.8, 0.58, 1.0),
                 "snow": (0.95, 0.96, 0.98, 1.0)}
GROUND_MESH_STEP = 0.02  # m between the ground mesh's vertices (the default map resolution)


def SoilColour(name: str) -> tuple:
    return GROUND_COLOUR.get(name) or BEKKER_COLOUR.get(name) or DEFAULT_GROUND_COLOUR


def GroundMesh(ground, terrain: str, lo, hi, step: float = GROUND_MESH_STEP):
    """(vertices 3 x N, faces 3 x M, colours 3 x N) of the ground over [lo, hi] (x, y): the height
    map's surface (z = 0 without one), each vertex coloured by its soil (the patch's, or the
    terrain's)."""
    xs = np.arange(lo[0], hi[0] + step / 2, step)
    ys = np.arange(lo[1], hi[1] + step / 2, step)
    X, Y = np.meshgrid(xs, ys)
    Z = ground.height_map.height(X, Y) if ground.height_map is not None else np.zeros_like(X)
    names = [terrain, *(s.name for s in ground.soils)]
    palette = np.array([SoilColour(n)[:3] for n in names])
    C = palette[np.asarray(ground.patches.index(X, Y), int)]
    ny, nx = X.shape
    idx = np.arange(nx * ny).reshape(ny, nx)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    faces = np.hstack([np.vstack([a, b, d]), np.vstack([a, d, c])]).astype(np.int32)
    vertices = np.vstack([X.ravel(), Y.ravel(), np.asarray(Z, float).ravel()])
    return np.asfortranarray(vertices), np.asfortranarray(faces), np.asfortranarray(C.reshape(-1, 3).T)

_meshcat = None  # one Meshcat server per process, reused (each opens a local port)


def _get_meshcat():
    global _meshcat
    if _meshcat is None:
        import logging

        from pydrake.geometry import StartMeshcat

        drake_log = logging.getLogger("drake")  # Drake's spdlog messages come through here
        previous = drake_log.level
        drake_log.setLevel(logging.WARNING)  # no "Meshcat listening" line in a worker's output
        try:
            _meshcat = StartMeshcat()
        finally:
            drake_log.setLevel(previous)
    return _meshcat


def ReplayHtml(times, states, target=None, terrain: str = "", ee=None, fps: float = REPLAY_FPS,
               footprints=None, foot_radius: float = 0.05, ground=None, robot=None) -> str:
    """The HTML text of a replay of logged plant states.

    Args:
        times: N sample times (s).
        states: (nq + nv) x N plant states.
        target: p_W of the target (m), drawn as a sphere, or None.
        terrain: terrain name, for the ground's colour.
        ee: 3 x N end-effector positions (m), drawn as a line, or None.
        footprints: rows of (x, y, plastic depth z_p, peak pressure, t_made) of a plastic soil
            (BekkerSoilForce.Footprints), drawn as discs of `foot_radius` on the surface, darker
            where deeper, each shown from the time it was made.
        ground: the station's StationGround (a height map, soil patches), drawn as a mesh coloured
            by soil; None: a flat box of the terrain's colour.
        robot: the RobotSpec whose states these are (its URDFs' visuals), or None: the paper's.
    """
    from pydrake.geometry import (
        Box,
        Cylinder,
        MeshcatVisualizer,
        MeshcatVisualizerParams,
        Rgba,
        Role,
        Sphere,
    )
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder

    from locosoil.models.robots.robot import AddRobot

    meshcat = _get_meshcat()
    meshcat.Delete()
    meshcat.DeleteRecording()
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.0), builder)
    if robot is not None:
        from locosoil.models.robots.loader import AddRobotFromSpec

        AddRobotFromSpec(plant, robot, light_visuals=True)  # a page of 1 MB, not 120
    else:
        AddRobot(plant)
    plant.Finalize()
    params = MeshcatVisualizerParams(role=Role.kIllustration, publish_period=1.0 / fps)
    viz = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    pctx = plant.GetMyContextFromRoot(ctx)
    # The ground: GROUND_SIZE about the start, grown to cover the trunk's path (a walk, a fetch).
    xy = np.asarray(states, float)[4:6]
    xy = xy[:, np.all(np.isfinite(xy), axis=0)] if xy.size else np.zeros((2, 1))
    lo = np.minimum([0.3 - GROUND_SIZE[0] / 2, -GROUND_SIZE[1] / 2], xy.min(axis=1, initial=0.0) - 1.2)
    hi = np.maximum([0.3 + GROUND_SIZE[0] / 2, GROUND_SIZE[1] / 2], xy.max(axis=1, initial=0.0) + 1.2)
    if ground is not None:
        meshcat.SetTriangleColorMesh("/locosoil/ground", *GroundMesh(ground, terrain, lo, hi))
    else:
        meshcat.SetObject("/locosoil/ground", Box(hi[0] - lo[0], hi[1] - lo[1], GROUND_SIZE[2]),
                          Rgba(*SoilColour(terrain)))
        meshcat.SetTransform("/locosoil/ground", RigidTransform([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2,
                                                                 -GROUND_SIZE[2] / 2]))
    if target is not None:
        meshcat.SetObject("/locosoil/target", Sphere(0.03), Rgba(0.1, 0.8, 0.2, 1.0))
        meshcat.SetTransform("/locosoil/target", RigidTransform(np.asarray(target, float)))
    if ee is not None and np.asarray(ee).shape[1] > 1:
        meshcat.SetLine("/locosoil/end_effector_path", np.asarray(ee, float), 2.0, Rgba(0.1, 0.1, 0.9, 1.0))
    times = np.asarray(times, float)
    nq = plant.num_positions()
    prints = [] if footprints is None else np.asarray(footprints, float)
    deepest = max([p[2] for p in prints] + [1e-9])
    for j, p in enumerate(prints):  # on the surface, brown to black with depth
        shade = 1.0 - 0.8 * p[2] / deepest
        meshcat.SetObject(f"/locosoil/footprints/{j}", Cylinder(foot_radius, 0.002),
                          Rgba(0.45 * shade, 0.3 * shade, 0.15 * shade, 1.0))
        z = 0.0 if ground is None or ground.height_map is None else float(ground.height_map.height(p[0], p[1]))
        meshcat.SetTransform(f"/locosoil/footprints/{j}", RigidTransform([p[0], p[1], z + 0.001]))
    animation = viz.StartRecording(set_transforms_while_recording=False)
    for j, p in enumerate(prints):
        if p[4] > times[0]:
            animation.SetProperty(0, f"/locosoil/footprints/{j}", "visible", False)
            animation.SetProperty(int(round((p[4] - times[0]) * fps)), f"/locosoil/footprints/{j}", "visible", True)
    next_frame = times[0] if len(times) else 0.0
    for k, t in enumerate(times):
        if t + 1e-9 < next_frame and k != len(times) - 1:
            continue
        next_frame = t + 1.0 / fps
        q = states[:nq, k]
        if not np.all(np.isfinite(q)):
            break  # a diverged run: replay up to its last finite state
        ctx.SetTime(float(t))
        plant.SetPositions(pctx, q)
        diagram.ForcedPublish(ctx)
    viz.StopRecording()
    viz.PublishRecording()
    html = meshcat.StaticHtml()
    meshcat.DeleteRecording()
    return html


def WriteReplay(path, times, states, target=None, terrain: str = "", ee=None, **footprints) -> Path:
    """Writes ReplayHtml(...) to `path` atomically (footprints: ReplayHtml's footprints,
    foot_radius, ground and robot); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(ReplayHtml(times, states, target, terrain, ee, **footprints))
    tmp.replace(path)
    return path
