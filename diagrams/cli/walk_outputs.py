"""What `walk` prints and writes beside its JSON: the soil learnt under each foot, its figure
against the truth, and the walk's logs as a compressed .npz."""

from pathlib import Path

import numpy as np


def PrintSoilEstimate(r) -> None:
    """One line per foot: the learnt soil at the end and its error against the truth."""
    est = r.soil_estimate or {}
    for leg, e in (est.get("soil_estimate") or {}).items():
        err = est["soil_estimate_error"][leg]
        mu = f"mu {'>= ' if e['mu_is_bound'] else ''}{e['mu']:.2f}"
        if err.get("K_N_rel") is not None:
            normal = (f"K_N {e['K_N']:.3g} ({100 * err['K_N_rel']:+.1f} %), damping {e['damping']:.3g} "
                      f"({100 * err['damping_rel']:+.0f} %), n {e['n']:.2f} ({e['law']})")
        else:
            normal = f"K_N {e['K_N']:.3g}, n {e['n']:.2f} (a Bekker soil: no spring-damper truth)"
        truth = f"error {err['mu_abs']:.2f}" if not err["mu_is_bound"] else \
            ("a correct bound" if err["mu_bound_correct"] else "a WRONG bound")
        valid = "" if e["normal_valid"] else " [not valid: kept the prior]"
        print(f"  soil learnt under {leg} ({err['soil']}): {normal}{valid}; {mu} ({truth})")
    for g in est.get("soil_estimate_reconvergence") or ():
        if g["time"] is not None:
            print(f"  {g['leg']} onto {g['soil']} at {g['touchdown']:.2f} s: stiffness within 10 % after "
                  f"{g['time']:.2f} s")


def SaveSoilEstimatePlot(r, logs, out_dir) -> Path:
    from locosoil.analysis.figures import plots
    from locosoil.analysis.figures.soil_estimate_plots import PlotSoilEstimate
    from locosoil.analysis.outcome.soil_estimate_metrics import feet_regions

    regions = feet_regions(logs["contact_state"], logs["ground"].patches.index) if logs["ground"] is not None else None
    fig = PlotSoilEstimate(logs["times"], logs["soil_estimate"], logs["soil_truths"], regions,
                           f"soil learnt during the {r.gait} on {r.terrain}")
    return plots.SaveFigure(fig, Path(out_dir) / f"soil_estimate_{r.gait}_{r.terrain}.png")


LOG_KEYS = ("times", "state", "contact", "contact_state", "soil_estimate")


def SaveWalkLogs(path, logs) -> Path:
    """The walk's logs (LOG_KEYS, each sample a column) as a compressed .npz, written atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez_compressed(tmp, **{k: np.asarray(logs[k]) for k in LOG_KEYS})
    tmp.replace(path)
    return path
