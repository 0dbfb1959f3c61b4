"""The soil estimate against time (matplotlib Figure, no display): per parameter (stiffness,
damping, exponent, friction) each foot's estimate, with the truth of the soil under that foot at
each sample (a ground map's patches change it) drawn dashed; a friction known only as a lower
bound is drawn as dots."""

import numpy as np
from matplotlib.figure import Figure

from locosoil.models.robots.robot import LEG_NAMES
from locosoil.systems.soil.soil_estimate import F, foot_rows


def PlotSoilEstimate(times, estimate, truths, region_of_feet=None, title: str = "") -> Figure:
    """times (N), estimate (60 x N: the `soil_estimate` log), truths (SoilTruth per region, 0 the
    scenario's terrain), region_of_feet (4 x N region indices, or None: region 0 everywhere)."""
    rows = foot_rows(estimate)
    regions = np.zeros((len(LEG_NAMES), len(times)), int) if region_of_feet is None else np.asarray(region_of_feet)
    fig = Figure(figsize=(11, 8))
    axes = fig.subplots(2, 2).ravel()
    panels = (("K_N", "K_N", "stiffness K_N (N/m^n)", True), ("damping", "damping", "damping (B_N or lambda)", True),
              ("n", "n", "exponent n", False), ("mu", "mu", "friction mu", False))
    for ax, (field, truth_field, label, log) in zip(axes, panels):
        for i, leg in enumerate(LEG_NAMES):
            y = rows[i, F[field]].astype(float)
            if field == "mu":
                bound = rows[i, F["mu_is_bound"]] > 0.5
                ax.plot(times, np.where(bound, np.nan, y), lw=0.9, color=f"C{i}", label=leg)
                ax.plot(times[bound], y[bound], ".", ms=1.5, color=f"C{i}")
            else:
                valid = rows[i, F["normal_valid"]] > 0.5
                ax.plot(times, np.where(valid, y, np.nan), lw=0.9, color=f"C{i}", label=leg)
            truth = np.array([getattr(truths[k], truth_field) for k in regions[i]], dtype=float)
            ax.plot(times, truth, "--", lw=0.8, color=f"C{i}")
        if log:
            ax.set_yscale("log")
        ax.set_xlabel("t (s)")
        ax.set_title(label + " (dashed: truth)", fontsize=9)
    axes[0].legend(fontsize=7)
    fig.suptitle(title or "soil estimate per foot")
    fig.tight_layout()
    return fig
