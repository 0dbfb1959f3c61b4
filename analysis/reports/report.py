"""Tables of a reproduction: per-case rows, CSV and Markdown files, the terminal table, and the
logs of one case as a .npz file. Pure functions of the cases' outcome dicts (what a case's JSON
holds) and of numpy arrays.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

LOG_KEYS = ("times", "state", "ee", "contact_state", "actuation", "mpc_times", "leg_status",
            "arm_status", "foot_forces")

# Columns of table_III.csv: (header, how to get it from a case's outcome dict). Lengths in m.
CSV_COLUMNS = (
    ("case", lambda r: r["case"]),
    ("terrain", lambda r: r["terrain"]),
    ("target_x", lambda r: r["target"][0]),
    ("target_y", lambda r: r["target"][1]),
    ("target_z", lambda r: r["target"][2]),
    ("ee_x", lambda r: r["ee_final"][0]),
    ("ee_y", lambda r: r["ee_final"][1]),
    ("ee_z", lambda r: r["ee_final"][2]),
    ("err_x", lambda r: r["error_abs"][0]),
    ("err_y", lambda r: r["error_abs"][1]),
    ("err_z", lambda r: r["error_abs"][2]),
    ("err_norm", lambda r: r["error_norm"]),
    ("settle_time_s", lambda r: r["settle_time"]),
    ("trunk_tilt_max_deg", lambda r: r["trunk_tilt_max_deg"]),
    ("trunk_height_change", lambda r: r["trunk_height_change"]),
    ("foot_slip_max", lambda r: r["foot_slip_max"]),
    ("sinkage_max", lambda r: r["sinkage_max"]),
    ("paper_err_x", lambda r: _paper(r, 0)),
    ("paper_err_y", lambda r: _paper(r, 1)),
    ("paper_err_z", lambda r: _paper(r, 2)),
    ("success", lambda r: r["success"]),
    ("failure", lambda r: r.get("failure") or ""),
)


def _paper(r, i):
    e = r.get("paper_error")
    return e[i] if e else None


def SaveLogs(path, logs) -> Path:
    """Writes a ReachLogs' arrays (LOG_KEYS) to a compressed .npz, atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez_compressed(tmp, **{k: np.asarray(getattr(logs, k)) for k in LOG_KEYS})
    tmp.replace(path)
    return path


def LoadLogs(path) -> dict:
    """The arrays SaveLogs wrote, by name."""
    with np.load(path) as f:
        return {k: f[k] for k in f.files}


def WriteCsv(rows, path) -> Path:
    """table_III.csv: one line per case, SI units (m, s, deg)."""
    path = Path(path)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([h for h, _ in CSV_COLUMNS])
    for r in rows:
        w.writerow(["" if v is None else v for v in (f(r) for _, f in CSV_COLUMNS)])
    path.write_text(buf.getvalue())
    return path


def _mm(x, digits=4):
    return "-" if x is None or not math.isfinite(x) else f"{1e3 * x:.{digits}f}"


def _triple_mm(v, digits):
    return "-" if not v else " / ".join(_mm(x, digits) for x in v)


def _settle(r):
    s = r.get("settle_time")
    return "never" if s is None or not math.isfinite(s) else f"{s:.3f}"


def MarkdownTable(rows) -> str:
    """table_III.md: ours beside the paper's, lengths in mm."""
    out = [
        "| case | target (m) | final end effector (m) | error x / y / z (mm) | norm (mm) | paper x / y / z (mm) "
        "| settle (s) | max tilt (deg) | height change (mm) | max slip (mm) | max sinkage (mm) | success |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        out.append(
            f"| {r['case']} | {_vec(r['target'], 4)} | {_vec(r['ee_final'], 6)} | {_triple_mm(r['error_abs'], 4)} "
            f"| {_mm(r['error_norm'])} | {_triple_mm(r.get('paper_error'), 1)} | {_settle(r)} "
            f"| {r['trunk_tilt_max_deg']:.4f} | {_mm(r['trunk_height_change'], 3)} | {_mm(r['foot_slip_max'])} "
            f"| {_mm(r['sinkage_max'])} | {'yes' if r['success'] else 'no: ' + (r.get('failure') or 'error > 5 mm')} |"
        )
    return "\n".join(out) + "\n"


def _vec(v, digits):
    return "[" + ", ".join(f"{x:.{digits}f}" for x in v) + "]"


def TerminalTable(rows) -> str:
    """The summary printed at the end of a reproduction: ours beside the paper's (mm)."""
    head = (f"{'case':<16}{'ours |err| x / y / z (mm)':>30}{'norm (mm)':>10}{'paper x / y / z (mm)':>24}"
            f"{'settle s':>10}{'tilt deg':>10}{'slip mm':>9}  ok")
    lines = [head, "-" * len(head)]
    for r in rows:
        e = r["error_abs"]
        ours = " / ".join(f"{1e3 * x:8.1e}" for x in e)
        paper = _triple_mm(r.get("paper_error"), 1)
        lines.append(
            f"{r['case']:<16}{ours:>30}{1e3 * r['error_norm']:>10.1e}{paper:>24}{_settle(r):>10}"
            f"{r['trunk_tilt_max_deg']:>10.4f}{1e3 * r['foot_slip_max']:>9.4f}  {'yes' if r['success'] else 'NO'}"
        )
    return "\n".join(lines)


def WorstCase(rows):
    """The row with the largest per-axis error (the bound every case is held to), or None."""
    return max(rows, key=lambda r: max(r["error_abs"]), default=None)
