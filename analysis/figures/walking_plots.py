"""The figures of one walk (matplotlib Figures, no display): the trunk's path (top view, with the
footholds), its speed against the command, the gait diagram (planned stance against the
detected one, per foot), and the feet's heights with the soil's vertical forces; on a plastic
soil, the footprints left (top view, coloured by depth); a fetch's path to its target and the
end effector's error against time."""

import numpy as np
from matplotlib.figure import Figure

from locosoil.models.robots.robot import LEG_NAMES
from locosoil.systems.soil.contact_state import foot_force, foot_position


def PlotWalk(logs, schedule, command_speed: float, title: str = "") -> Figure:
    """logs: RunWalk's (times, state, contact, contact_state); schedule: its GaitSchedule."""
    t, x, contact, cs = logs["times"], logs["state"], logs["contact"], logs["contact_state"]
    fig = Figure(figsize=(11, 8))
    (a_path, a_speed), (a_gait, a_feet) = fig.subplots(2, 2)
    a_path.plot(x[4], x[5], "k-", lw=1, label="trunk")
    for i, leg in enumerate(LEG_NAMES):
        p = foot_position(cs, leg)
        down = (contact[i] > 0.5) & (p[2] <= 0.0)
        a_path.plot(p[0, down], p[1, down], ".", ms=2, label=f"{leg} footholds")
    a_path.set_aspect("equal", "datalim")
    a_path.set_xlabel("x (m)")
    a_path.set_ylabel("y (m)")
    a_path.set_title("path (top view)")
    a_path.legend(fontsize=6)
    dt = np.gradient(t)
    v = np.hypot(np.gradient(x[4]) / dt, np.gradient(x[5]) / dt)
    a_speed.plot(t, v, lw=0.8, label="trunk speed")
    a_speed.axhline(command_speed, color="k", ls="--", lw=0.8, label="command")
    a_speed.set_xlabel("t (s)")
    a_speed.set_ylabel("m/s")
    a_speed.legend(fontsize=7)
    for i, leg in enumerate(LEG_NAMES):
        planned = np.array([schedule.in_stance(leg, ti) for ti in t])
        a_gait.fill_between(t, i + 0.05, i + 0.45, where=planned, step="post", color="0.7", lw=0)
        a_gait.fill_between(t, i + 0.5, i + 0.95, where=contact[i] > 0.5, step="post", color="C0", lw=0)
    a_gait.set_yticks([i + 0.5 for i in range(len(LEG_NAMES))], LEG_NAMES)
    a_gait.set_xlabel("t (s)")
    a_gait.set_title("gait: planned stance (grey) and detected (blue)")
    for leg in LEG_NAMES:
        a_feet.plot(t, 1e2 * foot_position(cs, leg)[2], lw=0.7, label=f"{leg} height (cm)")
    ax2 = a_feet.twinx()
    for leg in LEG_NAMES:
        ax2.plot(t, foot_force(cs, leg)[2], lw=0.4, alpha=0.5)
    a_feet.set_xlabel("t (s)")
    a_feet.set_ylabel("foot height (cm)")
    ax2.set_ylabel("vertical soil force (N)")
    a_feet.legend(fontsize=6)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def PlotFootprints(footprints, radius: float, path_xy=None, title: str = "") -> Figure:
    """Top view of the footprints (rows of x, y, plastic depth z_p (m), ...: BekkerSoilForce's) as
    pads of `radius` (m) coloured by depth (mm), with the trunk's path (2 x N, m) if given."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    fig = Figure(figsize=(11, 3.5))
    ax = fig.subplots()
    fp = np.asarray(footprints, float)
    pads = PatchCollection([Circle((x, y), radius) for x, y in fp[:, :2]], cmap="viridis_r", edgecolor="k", lw=0.3)
    pads.set_array(1e3 * fp[:, 2])
    ax.add_collection(pads)
    fig.colorbar(pads, ax=ax, label="plastic depth (mm)")
    if path_xy is not None:
        ax.plot(path_xy[0], path_xy[1], "k-", lw=0.8, label="trunk path")
        ax.legend(fontsize=7)
    if len(fp):
        ax.set_xlim(fp[:, 0].min() - 3 * radius, fp[:, 0].max() + 3 * radius)
        ax.set_ylim(fp[:, 1].min() - 3 * radius, fp[:, 1].max() + 3 * radius)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or f"{len(fp)} footprints (top view)")
    fig.tight_layout()
    return fig


def PlotPathAndError(logs, times, error, error_label: str, title: str = "", target=None, mark_time=None,
                     levels=(5e-3, 1e-3)) -> Figure:
    """A loco-manipulation case: the top view of the trunk's path, its footholds, the end
    effector's path (and the target, if any); beside it `error` (m) against `times` on a log
    scale with the `levels` drawn, and `mark_time` (s, e.g. when a reach starts) marked."""
    x, contact, cs = logs["state"], logs["contact"], logs["contact_state"]
    fig = Figure(figsize=(11, 4.5))
    a_path, a_err = fig.subplots(1, 2)
    a_path.plot(x[4], x[5], "k-", lw=1, label="trunk")
    for i, leg in enumerate(LEG_NAMES):
        f = foot_position(cs, leg)
        down = (contact[i] > 0.5) & (f[2] <= 0.0)
        a_path.plot(f[0, down], f[1, down], ".", ms=2, label=f"{leg} footholds")
    ee = logs.get("end_effector_position")
    if ee is not None:
        a_path.plot(ee[0], ee[1], "b-", lw=0.6, label="end effector")
    if target is not None:
        a_path.plot(target[0], target[1], "g*", ms=12, label="target")
    a_path.set_aspect("equal", "datalim")
    a_path.set_xlabel("x (m)")
    a_path.set_ylabel("y (m)")
    a_path.set_title("path (top view)")
    a_path.legend(fontsize=6)
    a_err.semilogy(times, np.maximum(np.asarray(error, float), 1e-9), lw=0.8, label=error_label)
    for level, style in zip(levels, ("--", ":")):
        a_err.axhline(level, color="k", ls=style, lw=0.8, label=f"{level * 1e3:g} mm")
    if mark_time is not None:
        a_err.axvline(mark_time, color="C3", lw=0.8, label="reach starts")
    a_err.set_xlabel("t (s)")
    a_err.set_ylabel("m")
    a_err.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def PlotFetch(logs, target, reach_time: float, title: str = "") -> Figure:
    """A fetch (RunFetch's logs, with "end_effector_position"): PlotPathAndError of the end
    effector's distance to the target."""
    p = np.asarray(target, float)
    err = np.linalg.norm(logs["end_effector_position"] - p[:, None], axis=0)
    return PlotPathAndError(logs, logs["times"], err, "|p_WE - p_WT|", title, p, reach_time)
