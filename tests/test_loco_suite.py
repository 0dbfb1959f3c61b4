"""The loco-manipulation suite: its cases, its tables, its goldens (tests/goldens/loco.json,
rewritten only on purpose: pytest --update-goldens) and results/index.html in headless chromium."""

import csv
import io
import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

from locosoil.analysis.reports.loco_report import IndexHtml, LocoCsv, LocoMarkdown
from locosoil.diagrams.experiments.loco_suite import (FETCH_DISTANCE, FETCH_HEIGHT, FETCH_SECTORS_DEG, TARGETS, FetchTargets,
                                          LocoCases)
from locosoil.models.robots.robot import RobotGeometry
from locosoil.models.soils.terrains import SOFT_TERRAINS

GOLDENS = Path(__file__).parent / "goldens" / "loco.json"
TOLERANCES = {  # field: (abs, rel, why)
    "score": (3e-4, 0.0, "m; a hold's, a carry's largest gripper deviation: 3.07-3.64 mm measured, the "
                         "trot's bounce; 0.3 mm is a tenth of it"),
    "fetch_score": (1e-6, 0.0, "m; a fetch's worst axis: 4.8e-7 to 6.5e-7 m measured over the 12 fetches; "
                               "1e-6 lets it reach 1.65e-6 m, 2.5x the worst (was 2e-4 + 20 %: 300x)"),
    "time_to_target": (0.1, 0.0, "s; the reach's approach is 1.5 s of minimum jerk after a planned time"),
    "distance": (0.03, 0.0, "m walked; the route is planned, the trunk's sway adds centimetres"),
    "ee_deviation_rms": (3e-4, 0.2, "m; hold and carry only"),
    "ee_rotation_max": (0.3, 0.2, "deg; a hold's, a carry's largest gripper rotation, its whole pose held (issue "
                                  "22): 0.30-0.35 deg holding, 0.07-0.08 carrying, measured; the bar is 3 deg"),
    "trunk_tilt_max_deg": (0.3, 0.2, "deg; a transient peak of ~1 deg, sensitive to touchdown timing"),
    "fell": (0, 0.0, "bool: a case that falls is a regression"),
    "success": (0, 0.0, "bool: within the issue's bar"),
}


def test_fetch_targets_are_seeded_and_spread():
    a, b = FetchTargets(0), FetchTargets(0)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, FetchTargets(1))
    S = RobotGeometry().shoulder_position_standing()
    for p, (lo, hi) in zip(a, FETCH_SECTORS_DEG):
        d = p[0:2] - S[0:2]
        assert FETCH_DISTANCE[0] - 1e-4 <= np.hypot(*d) <= FETCH_DISTANCE[1] + 1e-4
        assert lo - 0.01 <= math.degrees(math.atan2(d[1], d[0])) <= hi + 0.01
        assert FETCH_HEIGHT[0] <= p[2] <= FETCH_HEIGHT[1]


def test_loco_cases_per_soil():
    cases = LocoCases()
    assert len(cases) == 5 * len(SOFT_TERRAINS)
    assert {json.loads(c.task)["kind"] for c in cases} == {"fetch", "hold", "carry"}
    carry = [c for c in cases if c.name.endswith("_carry")]
    assert all(c.scenario.payload == 2.0 for c in carry)
    assert all(json.loads(c.task)["distance"] == 3.0 for c in carry)
    assert all(json.loads(c.task)["distance"] == 0.3 for c in cases if c.name.endswith("_hold"))


def _row(kind, score, **kw):
    r = {"case": f"sand_{kind}", "terrain": "sand", "kind": kind, "score": score, "target_m": TARGETS[kind][0],
         "bar_m": TARGETS[kind][1], "meets_target": score <= TARGETS[kind][0], "success": True, "failure": None,
         "trunk_tilt_max_deg": 0.6, "sinkage_max": 3e-4, "realtime_factor": 1.0}
    if kind == "fetch":
        r.update(error_abs=[score, 0.0, 0.0], time_to_target=7.5, distance_walked=1.2, turn_deg=-20.0)
    else:
        r.update(ee_deviation_rms=score / 3, ee_orientation_deviation_max_deg=0.2, ee_frame="world",
                 distance_travelled=0.3)
    r.update(kw)
    return r


def test_loco_tables_carry_every_row_in_si_and_mm():
    rows = [_row("fetch", 6e-7), _row("hold", 2.2e-3), _row("carry", 6e-3, success=False, failure="x")]
    table = list(csv.DictReader(io.StringIO(LocoCsv(rows))))
    assert [t["case"] for t in table] == [r["case"] for r in rows]
    assert float(table[0]["score_m"]) == 6e-7 and float(table[0]["error_x_m"]) == 6e-7
    assert float(table[1]["ee_deviation_rms_m"]) == pytest.approx(2.2e-3 / 3)
    md = LocoMarkdown(rows)
    assert "| sand_fetch | fetch | 0.0006 (meets the target) | 1 / 5 |" in md
    assert "| sand_carry | carry | 6 | 5 / 5 |" in md and "no: x" in md


def test_index_links_every_file_and_shows_figures_inline():
    page = IndexHtml("t", [("Tables", [("table_loco.md", "table_loco.md")]),
                           ("Figures", [("sand_hold", "figures/sand_hold.png")]), ("Empty", [])])
    assert "href='table_loco.md'" in page and "<img src='figures/sand_hold.png'" in page
    assert "Empty" not in page and "<script" not in page


@pytest.fixture(scope="module")
def suite(tmp_path_factory):
    """The whole suite (20 cases, 2 workers, figures, no replays), its tables and index."""
    import contextlib

    from locosoil.diagrams.cli import commands_loco
    from locosoil.diagrams.experiments.loco_suite import RunLocoCase
    from locosoil.diagrams.experiments.reproduce import RunCases

    out = tmp_path_factory.mktemp("loco")
    with contextlib.redirect_stdout(io.StringIO()):
        rows = RunCases(LocoCases(), out, workers=2, replay=False, stream=io.StringIO(), runner=RunLocoCase)
        commands_loco.ReportLoco(rows, out)
    commands_loco.WriteIndex(out)
    return out, rows


def _fields(r):
    fetch = r["kind"] == "fetch"
    return {"score": None if fetch else r["score"], "fetch_score": r["score"] if fetch else None,
            "time_to_target": r.get("time_to_target"),
            "distance": r.get("distance_walked", r.get("distance_travelled")),
            "ee_deviation_rms": r.get("ee_deviation_rms"), "ee_rotation_max": r.get("ee_orientation_deviation_max_deg"),
            "trunk_tilt_max_deg": r["trunk_tilt_max_deg"],
            "fell": r["fell"], "success": r["success"]}


def _close(ours, golden, a, r):
    if golden is None or ours is None or isinstance(golden, bool) or a == 0 and r == 0:
        return ours == golden
    return abs(ours - golden) <= a + r * abs(golden)


@pytest.mark.slow
def test_loco_suite_goldens(suite, update_goldens):
    out, rows = suite
    assert not [r["case"] for r in rows if r.get("error")]
    ours = {r["case"]: _fields(r) for r in rows}
    if update_goldens:
        GOLDENS.write_text(json.dumps({"about": __doc__.splitlines()[0], "tolerances": {
            k: {"abs": a, "rel": rr, "why": w} for k, (a, rr, w) in TOLERANCES.items()}, "cases": ours}, indent=1) + "\n")
        pytest.skip("goldens rewritten")
    golden = json.loads(GOLDENS.read_text())["cases"]
    assert set(golden) == set(ours)
    bad = [f"{n} {k}: ours {ours[n][k]} golden {g[k]}" for n, g in golden.items() for k, (a, r, _) in TOLERANCES.items()
           if not _close(ours[n][k], g[k], a, r)]
    assert not bad, "\n".join(bad)


@pytest.mark.slow
def test_the_held_gripper_keeps_its_pose(suite):
    """The hold and the carry keep the gripper's whole pose (its standing orientation, target_rpy):
    the issue's 5 mm and 3 deg on every soil (qm_control holds 2.6 deg). Measured: 3.07-3.63 mm,
    0.07-0.35 deg; with the position alone the sand hold turned 7.73 deg."""
    _, rows = suite
    held = [r for r in rows if r["kind"] in ("hold", "carry")]
    assert len(held) == 8 and all(r["target_rpy"] is not None for r in held)
    assert all(r["ee_deviation_max"] <= 5e-3 and r["ee_orientation_deviation_max_deg"] <= 3.0 for r in held), \
        [(r["case"], r["ee_deviation_max"], r["ee_orientation_deviation_max_deg"]) for r in held]


@pytest.mark.slow
def test_loco_suite_writes_its_tables_and_figures(suite):
    out, rows = suite
    table = list(csv.DictReader(io.StringIO((out / "table_loco.csv").read_text())))
    assert [t["case"] for t in table] == [r["case"] for r in rows]
    for r in rows:
        assert (out / "figures" / f"{r['case']}.png").stat().st_size > 10_000
        assert json.loads((out / "cases" / f"{r['case']}.json").read_text())["score"] == r["score"]
    index = (out / "index.html").read_text()
    assert "table_loco.md" in index and all(f"figures/{r['case']}.png" in index for r in rows)


@pytest.mark.slow
def test_index_page_shows_the_figures_in_a_headless_browser(suite, tmp_path, chromium):
    """Opens results/index.html offline in headless chromium: the figure thumbnails are drawn
    (the figures' blue trunk-path and error lines, not a blank page of links)."""
    browser = chromium
    out, _ = suite
    shot = tmp_path / "shot.png"
    cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", "--no-first-run", "--allow-file-access-from-files",
           f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=5000", "--window-size=1200,1600",
           f"--screenshot={shot}", (out / "index.html").as_uri()]
    subprocess.run(cmd, capture_output=True, timeout=120, check=False)
    assert shot.is_file(), "chromium wrote no screenshot"
    from matplotlib.image import imread

    img = imread(shot)[..., :3]
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    coloured = (np.abs(r - g) > 0.15) | (np.abs(g - b) > 0.15)  # plot lines and markers, not text or white
    assert coloured.mean() > 0.002, f"no figures drawn ({coloured.mean():.4%} coloured pixels)"
