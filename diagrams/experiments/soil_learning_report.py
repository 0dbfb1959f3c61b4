"""The soil-estimation report's files: soil_estimation.json (every row) and soil_estimation.md (the
tables of the issue: the error per soil and parameter, the re-convergence times, the walk matrix
with and without adaptation), written atomically."""

import json
from pathlib import Path


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:.1f} %"


def _num(x, fmt="{:.3f}") -> str:
    return "-" if x is None else fmt.format(x)


def SoilTable(rows) -> list:
    lines = ["| soil | plant step (ms) | fell | K_N (3rd stance / end) | damping | n | mu | bounds (correct) | meets |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "after_three_stances" not in r:
            continue
        a, e = r["after_three_stances"], r["at_end"]
        step = "-" if r.get("time_step") is None else f"{1e3 * r['time_step']:g}"
        lines.append(f"| {r['case']} | {step} | {r['fell']} | {_pct(a['K_N_rel'])} / {_pct(e['K_N_rel'])} | "
                     f"{_pct(a['damping_rel'])} / {_pct(e['damping_rel'])} | {_num(a['n_abs'], '{:.3f}')} / "
                     f"{_num(e['n_abs'], '{:.3f}')} | {_num(a['mu_abs'], '{:.3f}')} / {_num(e['mu_abs'], '{:.3f}')} | "
                     f"{a['mu_bounds']}+{e['mu_bounds']} ({a['mu_bounds_correct'] and e['mu_bounds_correct']}) | "
                     f"{r['meets_targets']} |")
    return lines


def ChangeTable(rows) -> list:
    lines = []
    for r in rows:
        if r.get("case") != "change" or "events" not in r:
            continue
        lines += [f"Fell: {r['fell']}; worst re-convergence {_num(r['worst'], '{:.2f}')} s; meets: {r['meets_targets']}",
                  "", "| foot | onto | at (s) | stiffness within 10 % after (s) |", "|---|---|---|---|"]
        for e in r["events"]:
            lines.append(f"| {e['leg']} | {e['soil']} | {e['touchdown']:.2f} | {_num(e['time'], '{:.2f}')} |")
    return lines


def AdaptTable(rows) -> list:
    lines = ["| case | falls (adapted / fixed) | slip max (mm) | height rms (mm) | velocity rms (m/s) |",
             "|---|---|---|---|---|"]
    for r in rows:
        if "adapted" not in r:
            continue
        a, f = r["adapted"], r["fixed"]
        lines.append(f"| {r['case'][6:]} | {a['fell']} / {f['fell']} | {1e3 * a['foot_slip_max']:.1f} / "
                     f"{1e3 * f['foot_slip_max']:.1f} | {1e3 * a['trunk_height_rms_error']:.2f} / "
                     f"{1e3 * f['trunk_height_rms_error']:.2f} | {a['velocity_rms_error']:.3f} / "
                     f"{f['velocity_rms_error']:.3f} |")
    return lines


def WriteReport(out: Path, rows) -> None:
    from locosoil.diagrams.experiments.reproduce import AtomicWrite

    out.mkdir(parents=True, exist_ok=True)
    AtomicWrite(out / "soil_estimation.json", json.dumps({"rows": rows}, indent=1, default=str))
    md = ["# Soil estimation", "", "## Per soil (worst foot: after its third stance / at the end)", ""]
    md += SoilTable(rows) + ["", "## A change of soil under the feet", ""] + ChangeTable(rows)
    md += ["", "## The walk matrix with the learnt soil and with the fixed model", ""] + AdaptTable(rows)
    errors = [r for r in rows if "error" in r]
    if errors:
        md += ["", "## Errors", ""] + [f"- {r['case']}: {r['error']}" for r in errors]
    AtomicWrite(out / "soil_estimation.md", "\n".join(md) + "\n")
