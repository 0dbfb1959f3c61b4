"""Figures of one reach case's logs and of a reproduction's summary (matplotlib, no display).

Each function takes logs as a mapping of numpy arrays (what `SaveLogs` writes: `times`, `state`,
`ee`, `contact_state`, ...) and returns a matplotlib Figure; `SaveFigure` writes it as PNG. They
use `matplotlib.figure.Figure` directly, never pyplot, so they run in worker processes and
without a display.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from locosoil.analysis.outcome import metrics
from locosoil.models.robots.robot import LEG_NAMES
from locosoil.systems.soil.contact_state import contact_field

AXES = ("x", "y", "z")


def SaveFigure(fig: Figure, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path


def PlotEndEffector(logs, target, title: str = "") -> Figure:
    """The Fig. 5 analogue: end-effector position per axis vs time, against the target, in the
    world frame (top row) and relative to the trunk (bottom row, p_BE and the target's p_BT)."""
    t, ee, state = logs["times"], logs["ee"], logs["state"]
    target = np.asarray(target, float)
    p_BE = metrics.in_trunk_frame(state, ee)
    p_BT = metrics.in_trunk_frame(state, target)
    fig = Figure(figsize=(11, 5.5), layout="constrained")
    axs = fig.subplots(2, 3, sharex=True)
    for i, name in enumerate(AXES):
        ax = axs[0, i]
        ax.plot(t, ee[i], label="end effector")
        ax.axhline(target[i], color="k", ls="--", lw=1, label="target")
        ax.set_title(f"world {name}")
        ax.set_ylabel("m")
        ax = axs[1, i]
        ax.plot(t, p_BE[i], label="end effector")
        ax.plot(t, p_BT[i], "k--", lw=1, label="target")
        ax.set_title(f"trunk frame {name}")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("m")
    axs[0, 0].legend(loc="lower right", fontsize=8)
    fig.suptitle(title or "end-effector motion")
    return fig


def _two_panels(title: str, panels) -> Figure:
    """A figure of two time plots; panels: [(subtitle, unit, [(t, y, label or None), ...]), ...]."""
    fig = Figure(figsize=(9, 4), layout="constrained")
    for ax, (name, unit, lines) in zip(fig.subplots(1, 2), panels):
        for t, y, label in lines:
            ax.plot(t, y, label=label)
        ax.set_title(name)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(unit)
        if any(label for _, _, label in lines):
            ax.legend(fontsize=8)
    fig.suptitle(title)
    return fig


def PlotTrunk(logs, title: str = "") -> Figure:
    """Trunk height (m) and tilt (deg) over time."""
    t, state = logs["times"], logs["state"]
    return _two_panels(title or "trunk", [
        ("trunk height", "m", [(t, state[6], None)]),
        ("trunk tilt", "deg", [(t, np.degrees(metrics.trunk_tilt(state[0:4])), None)]),
    ])


def PlotFeet(logs, title: str = "") -> Figure:
    """Per-foot soil penetration d (mm) and vertical soil force f_z (N) over time."""
    t, cs = logs["times"], logs["contact_state"]
    return _two_panels(title or "feet", [
        ("penetration", "mm", [(t, 1e3 * contact_field(cs, leg, "d"), leg) for leg in LEG_NAMES]),
        ("vertical soil force", "N", [(t, contact_field(cs, leg, "f_z"), leg) for leg in LEG_NAMES]),
    ])


def PlotErrorSummary(rows) -> Figure:
    """Our steady-state error norm beside the paper's, per case (log scale, mm).

    Args:
        rows: dicts with `case`, `error_norm` (m) and `paper_error` ([3] m, or None).
    """
    names = [r["case"] for r in rows]
    ours = np.array([r["error_norm"] for r in rows]) * 1e3
    paper = np.array([np.linalg.norm(r["paper_error"]) if r.get("paper_error") else np.nan for r in rows]) * 1e3
    x = np.arange(len(rows))
    fig = Figure(figsize=(max(6, 0.7 * len(rows) + 2), 4.5), layout="constrained")
    ax = fig.subplots()
    floor = 1e-9  # mm; a bar needs a positive height on a log axis
    ax.bar(x - 0.2, np.maximum(ours, floor), 0.4, label="locosoil (Drake, MPC)")
    ax.bar(x + 0.2, np.nan_to_num(paper), 0.4, label="paper (Table III)")
    ax.axhline(5.0, color="r", ls="--", lw=1, label="5 mm (paper's best case)")
    ax.axhline(1.0, color="g", ls=":", lw=1, label="1 mm (our goal)")
    ax.set_yscale("log")
    ax.set_xticks(x, names, rotation=60, ha="right", fontsize=8)
    ax.set_ylabel("steady-state error norm (mm)")
    ax.legend(fontsize=8)
    fig.suptitle("steady-state error: ours beside the paper's")
    return fig


def PlotSweepErrors(rows) -> Figure:
    """A sweep's steady-state error norm (mm, log scale) per terrain, one dot per case: green
    succeeded, red failed; the 5 mm bound dashed."""
    terrains = list(dict.fromkeys(r["terrain"] for r in rows))
    fig = Figure(figsize=(max(5, 1.6 * len(terrains) + 2), 4.5), layout="constrained")
    ax = fig.subplots()
    rng = np.random.default_rng(0)
    for i, t in enumerate(terrains):
        rs = [r for r in rows if r["terrain"] == t and not r.get("error")]
        err = np.maximum(np.array([r["error_norm"] for r in rs], float) * 1e3, 1e-9)
        ok = np.array([bool(r["success"]) for r in rs])
        x = i + 0.15 * rng.standard_normal(len(rs))
        ax.scatter(x[ok], err[ok], s=10, color="tab:green", label="succeeded" if i == 0 else None)
        ax.scatter(x[~ok], err[~ok], s=14, color="tab:red", marker="x", label="failed" if i == 0 else None)
    ax.axhline(5.0, color="r", ls="--", lw=1, label="5 mm")
    ax.set_yscale("log")
    ax.set_xticks(range(len(terrains)), terrains)
    ax.set_ylabel("steady-state error norm (mm)")
    ax.legend(fontsize=8)
    n_ok = sum(1 for r in rows if r.get("success"))
    fig.suptitle(f"sweep: {n_ok} of {len(rows)} cases succeeded")
    return fig


def PlotEigenvalues(result: dict) -> Figure:
    """Eigenvalue maps of `locosoil stability`'s result: the station's (discrete, with the unit
    circle) and the leg and arm MPCs' closed loops."""
    fig = Figure(figsize=(12, 4.2), layout="constrained")
    axs = fig.subplots(1, 3)
    th = np.linspace(0, 2 * np.pi, 400)
    panels = [("station, open loop (h = %g ms)" % (1e3 * result["time_step"]), result["open_loop_eigenvalues"]),
              ("leg MPC closed loop (T = %g ms)" % (1e3 * result["controller_period"]),
               result["closed_loop_eigenvalues"]["leg"]),
              ("arm MPC closed loop", result["closed_loop_eigenvalues"]["arm"])]
    for ax, (title, ev) in zip(axs, panels):
        ev = np.array(ev)
        ax.plot(np.cos(th), np.sin(th), "k-", lw=0.8, label="unit circle")
        ax.scatter(ev[:, 0], ev[:, 1], s=14, marker="x", color="tab:blue")
        ax.set_aspect("equal")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("Re z")
        ax.set_ylabel("Im z")
    axs[0].legend(fontsize=8, loc="lower left")
    fig.suptitle(f"eigenvalues on {result['terrain']}")
    return fig


def PlotStabilitySweeps(result: dict) -> Figure:
    """Spectral radius against ground stiffness and controller period (model-based), and the
    simulated closed loop's error decay per 20 ms against the same."""
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    a, b = fig.subplots(1, 2)
    if "stiffness_sweep" in result:
        rows = result["stiffness_sweep"]["rows"]
        a.semilogx([r["K"] for r in rows], [r["spectral_radius"] for r in rows], "o-", ms=3,
                   label="leg MPC + model (rho)")
    if "simulated_stiffness_sweep" in result:
        rows = [r for r in result["simulated_stiffness_sweep"]["rows"] if r["decay_per_tick"] is not None]
        a.semilogx([r["value"] for r in rows], [r["decay_per_tick"] for r in rows], "s--", ms=4,
                   label="simulated: error decay / 20 ms")
    a.axhline(1.0, color="r", lw=1, ls=":")
    a.set_xlabel("ground K_N = K_H (N/m)")
    a.set_ylabel("spectral radius / decay per tick")
    a.legend(fontsize=8)
    if "period_sweep" in result:
        rows = result["period_sweep"]["rows"]
        b.plot([1e3 * r["period"] for r in rows], [r["leg_spectral_radius"] for r in rows], "o-", ms=3, label="leg (rho)")
        b.plot([1e3 * r["period"] for r in rows], [r["arm_spectral_radius"] for r in rows], "o-", ms=3, label="arm (rho)")
    if "simulated_period_sweep" in result:
        rows = [r for r in result["simulated_period_sweep"]["rows"] if r["decay_per_tick"] is not None]
        b.plot([1e3 * r["value"] for r in rows], [r["decay_per_tick"] for r in rows], "s--", ms=4,
               label="simulated: error decay / 20 ms")
    b.axhline(1.0, color="r", lw=1, ls=":")
    b.set_xlabel("controller period (ms)")
    b.legend(fontsize=8)
    fig.suptitle(f"sweeps on {result['terrain']}")
    return fig
