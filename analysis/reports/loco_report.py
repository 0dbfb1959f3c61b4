"""The loco-manipulation suite's tables and the results index page: pure functions of outcome
rows (the dicts `diagrams.experiments.loco_suite.RunLocoCase` writes) and of file lists."""

import csv
import html
import io

LOCO_COLUMNS = (  # (header, row -> value): SI units (m, s, deg)
    ("case", lambda r: r["case"]),
    ("terrain", lambda r: r.get("terrain")),
    ("kind", lambda r: r.get("kind")),
    ("score_m", lambda r: r.get("score")),  # fetch: the worst axis' error; hold, carry: the largest deviation
    ("target_m", lambda r: r.get("target_m")),
    ("bar_m", lambda r: r.get("bar_m")),
    ("meets_target", lambda r: r.get("meets_target")),
    ("error_x_m", lambda r: (r.get("error_abs") or [None] * 3)[0]),
    ("error_y_m", lambda r: (r.get("error_abs") or [None] * 3)[1]),
    ("error_z_m", lambda r: (r.get("error_abs") or [None] * 3)[2]),
    ("time_to_target_s", lambda r: r.get("time_to_target")),
    ("distance_m", lambda r: r.get("distance_walked", r.get("distance_travelled"))),
    ("turn_deg", lambda r: r.get("turn_deg")),
    ("ee_deviation_rms_m", lambda r: r.get("ee_deviation_rms")),
    ("ee_rotation_max_deg", lambda r: r.get("ee_orientation_deviation_max_deg")),
    ("trunk_tilt_max_deg", lambda r: r.get("trunk_tilt_max_deg")),
    ("sinkage_max_m", lambda r: r.get("sinkage_max")),
    ("realtime_factor", lambda r: r.get("realtime_factor")),
    ("success", lambda r: r.get("success")),
    ("failure", lambda r: r.get("failure")),
)


def LocoCsv(rows) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([h for h, _ in LOCO_COLUMNS])
    for r in rows:
        w.writerow(["" if v is None else v for v in (f(r) for _, f in LOCO_COLUMNS)])
    return buf.getvalue()


def _mm(x, fmt=".3g"):
    return "-" if x is None else format(1e3 * x, fmt)


def LocoMarkdown(rows) -> str:
    """One line per case, lengths in mm: the score against the issue's target and bar."""
    out = ["| case | task | score (mm) | target / bar (mm) | detail | time to target (s) | distance (m) "
           "| tilt max (deg) | sinkage max (mm) | success |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r.get("error"):
            out.append(f"| {r['case']} | {r.get('kind', '-')} | - | - | error: {r['error']} | - | - | - | - | no |")
            continue
        if r["kind"] == "fetch":
            e = r["error_abs"]
            detail = f"x / y / z {_mm(e[0])} / {_mm(e[1])} / {_mm(e[2])}; turned {r['turn_deg']:+.0f} deg"
            ttt = "never" if r.get("time_to_target") is None else f"{r['time_to_target']:.2f}"
            dist = r["distance_walked"]
        else:
            detail = (f"rms {_mm(r['ee_deviation_rms'])}, rotation max {r['ee_orientation_deviation_max_deg']:.2f} deg"
                      f" ({r['ee_frame']} frame)")
            ttt, dist = "-", r["distance_travelled"]
        mark = " (meets the target)" if r["meets_target"] else ""
        out.append(f"| {r['case']} | {r['kind']} | {_mm(r['score'])}{mark} | {_mm(r['target_m'], 'g')} / "
                   f"{_mm(r['bar_m'], 'g')} | {detail} | {ttt} | {dist:.2f} | {r['trunk_tilt_max_deg']:.2f} "
                   f"| {_mm(r['sinkage_max'])} | {'yes' if r['success'] else 'no: ' + str(r.get('failure'))} |")
    return "\n".join(out) + "\n"


def IndexHtml(title: str, sections) -> str:
    """A self-contained page: per section (heading, [(label, relative path)]), its links; image
    paths (.png, .svg) are shown inline as thumbnails that link to the full figure."""
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>",
             "<style>body{font-family:sans-serif;margin:2em;max-width:1200px}h2{border-bottom:1px solid #ccc}"
             "figure{display:inline-block;margin:6px;text-align:center;font-size:12px}"
             "img{width:260px;border:1px solid #ddd}li{margin:2px 0}</style></head><body>",
             f"<h1>{html.escape(title)}</h1>"]
    for heading, links in sections:
        if not links:
            continue
        parts.append(f"<h2>{html.escape(heading)}</h2>")
        images = [(lab, p) for lab, p in links if p.lower().endswith((".png", ".svg"))]
        others = [(lab, p) for lab, p in links if not p.lower().endswith((".png", ".svg"))]
        if others:
            parts.append("<ul>" + "".join(f"<li><a href='{html.escape(p)}'>{html.escape(lab)}</a></li>"
                                          for lab, p in others) + "</ul>")
        for lab, p in images:
            parts.append(f"<figure><a href='{html.escape(p)}'><img src='{html.escape(p)}' alt='{html.escape(lab)}'>"
                         f"</a><figcaption>{html.escape(lab)}</figcaption></figure>")
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"
