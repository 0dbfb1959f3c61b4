"""The paper's Table III protocol: scenarios, the reproduction directory, golden outcomes.

The 12 cases run once per session (2 worker processes, ~40 s) into a temporary directory; the
tests then read what `locosoil reproduce` would leave in results/.
"""

import csv
import json
import math
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from locosoil.diagrams.scenario.robot import check_reachable
from locosoil.diagrams.experiments.reproduce import LoadFinished, RunCases, WriteDiagramSvg, WriteReport
from locosoil.diagrams.experiments.table_iii import (
    TARGET_AZIMUTH_DEG,
    TARGET_DISTANCE,
    TARGET_ELEVATION_DEG,
    RandomCases,
    RandomTargets,
    TableIIICases,
)
from locosoil.models.robots.robot import RobotGeometry
from locosoil.models.soils.terrains import SOFT_TERRAINS, PaperTableIII

GOLDENS = Path(__file__).parent / "goldens" / "table_III.json"
GOLDEN_FIELDS = ("error_abs", "ee_final", "settle_time", "trunk_tilt_max_deg", "trunk_height_change",
                 "foot_slip_max", "sinkage_max", "mpc_fallbacks", "saturation_ticks", "success")

pytestmark = pytest.mark.slow


def test_scenarios_are_the_papers_rows():
    cases = TableIIICases()
    paper = PaperTableIII()
    assert [c.name for c in cases] == [f"{p.terrain}_{p.case}" for p in paper]
    for c, p in zip(cases, paper):
        assert c.scenario.terrain == p.terrain and tuple(c.scenario.target) == p.target
        assert c.paper_error == list(p.error)
        assert c.scenario.duration == 5.0 and c.scenario.time_step is None  # the paper's 0.5 ms


def test_random_targets_are_seeded_reachable_and_in_the_region():
    a, b = RandomTargets(40, seed=7), RandomTargets(40, seed=7)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(RandomTargets(10, seed=7), a[:10])  # a longer list extends a shorter one
    assert not np.array_equal(a, RandomTargets(40, seed=8))
    S = RobotGeometry().shoulder_position_standing()
    d = a - S
    r = np.linalg.norm(d, axis=1)
    az = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
    el = np.degrees(np.arcsin(d[:, 2] / r))
    tol = 1e-3  # targets are rounded to 0.1 mm
    assert np.all((r >= TARGET_DISTANCE[0] - tol) & (r <= TARGET_DISTANCE[1] + tol))
    assert np.all((az >= TARGET_AZIMUTH_DEG[0] - 0.1) & (az <= TARGET_AZIMUTH_DEG[1] + 0.1))
    assert np.all((el >= TARGET_ELEVATION_DEG[0] - 0.1) & (el <= TARGET_ELEVATION_DEG[1] + 0.1))
    for p in a:
        check_reachable(p)
    # The paper's own targets lie in the same region (it was drawn around them).
    for p in PaperTableIII():
        dp = np.asarray(p.target) - S
        assert TARGET_DISTANCE[0] <= np.linalg.norm(dp) <= TARGET_DISTANCE[1]
    cases = RandomCases(2, seed=7)
    assert [c.name for c in cases] == [f"{t}_r{k}" for t in SOFT_TERRAINS for k in (1, 2)]
    assert cases[0].scenario.target == cases[2].scenario.target  # same targets on every terrain


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    rows = RunCases(TableIIICases(), out, workers=2)
    WriteReport(rows, out)
    WriteDiagramSvg(out)
    return out, rows


def _check(field, ours, golden, tol):
    ours, golden = np.atleast_1d(np.asarray(ours, float)), np.atleast_1d(np.asarray(golden, float))
    bound = tol["abs"] + tol["rel"] * np.abs(golden)
    return bool(np.all(np.abs(ours - golden) <= bound)), f"{field}: ours {ours.tolist()} golden {golden.tolist()} (+-{bound.tolist()})"


def test_golden_outcomes(reproduction, update_goldens):
    _, rows = reproduction
    data = json.loads(GOLDENS.read_text())
    if update_goldens:
        data["cases"] = {r["case"]: {f: r[f] for f in GOLDEN_FIELDS} for r in rows}
        GOLDENS.write_text(json.dumps(data, indent=2) + "\n")
        pytest.skip(f"rewrote {GOLDENS}")
    assert set(data["cases"]) == {r["case"] for r in rows}, "goldens and cases differ: regenerate on purpose"
    failures = []
    for r in rows:
        for f in GOLDEN_FIELDS:
            ok, msg = _check(f, r[f], data["cases"][r["case"]][f], data["tolerances"][f])
            if not ok:
                failures.append(f"{r['case']} {msg}")
    assert not failures, "\n".join(failures)


def test_hard_bounds_every_case(reproduction):
    _, rows = reproduction
    assert len(rows) == 12
    for r in rows:
        assert r["success"] and r["failure"] is None, r["case"]
        # The paper's best case (5 mm per axis) everywhere, and our own goal of 1 mm.
        assert max(r["error_abs"]) <= 5e-3 and max(r["error_abs"]) <= 1e-3, r["case"]
        assert r["trunk_tilt_max_deg"] <= 5.0 and r["foot_slip_max"] <= 1e-3


def test_reproduction_directory(reproduction):
    out, rows = reproduction
    with open(out / "table_III.csv") as f:
        table = list(csv.DictReader(f))
    assert [t["case"] for t in table] == [r["case"] for r in rows]
    for t, r in zip(table, rows):
        assert math.isclose(float(t["err_norm"]), r["error_norm"], rel_tol=1e-12)
        assert float(t["paper_err_x"]) == r["paper_error"][0]
    md = (out / "table_III.md").read_text()
    assert all(f"| {r['case']} |" in md for r in rows)
    for r in rows:
        for kind in ("end_effector", "trunk", "feet"):
            assert (out / "figures" / f"{r['case']}_{kind}.png").stat().st_size > 10_000
        html = (out / "replays" / f"{r['case']}.html").read_text()
        assert len(html) > 1_000_000 and "<script src=\"http" not in html  # self-contained
        logs = np.load(out / "cases" / f"{r['case']}.npz")
        assert logs["state"].shape[0] == 49 and logs["times"][-1] == pytest.approx(5.0)
        case_json = json.loads((out / "cases" / f"{r['case']}.json").read_text())
        for field in ("terrain", "target", "ee_final", "error_abs", "error_norm", "settle_time",
                      "trunk_tilt_max_deg", "trunk_height_change", "foot_slip_max", "sinkage_max",
                      "mpc_solve_ms_p50", "mpc_solve_ms_p99", "realtime_factor", "sim_step", "success"):
            assert field in case_json
    assert (out / "figures" / "error_summary.png").is_file()
    dot = (out / "closed_loop.dot").read_text()
    assert "leg_force_mpc" in dot and "arm_motion_mpc" in dot and "soil" in dot
    if shutil.which("dot") or os.environ.get("LOCOSOIL_REQUIRE_TOOLS"):
        svg = (out / "closed_loop.svg").read_text()
        assert "<svg" in svg and "leg_force_mpc" in svg


def test_resume_skips_finished_cases_and_reruns_changed_ones(tmp_path):
    import dataclasses
    import io

    (case,) = [c for c in TableIIICases() if c.name == "sand_1"]
    case = dataclasses.replace(case, scenario=dataclasses.replace(case.scenario, duration=0.3))
    first = RunCases([case], tmp_path, replay=False, figures=False, stream=io.StringIO())
    stream = io.StringIO()
    again = RunCases([case], tmp_path, replay=False, figures=False, stream=stream)
    assert again == first and "resuming: 1 of 1" in stream.getvalue() and "[1/1]" not in stream.getvalue()
    changed = dataclasses.replace(case, scenario=dataclasses.replace(case.scenario, duration=0.2))
    assert LoadFinished(tmp_path, changed) is None  # a different scenario is not "finished"
    stream = io.StringIO()
    (rerun,) = RunCases([changed], tmp_path, replay=False, figures=False, stream=stream)
    assert "[1/1] sand_1" in stream.getvalue() and rerun["duration"] == pytest.approx(0.2)


def test_replay_draws_the_robot_in_a_headless_browser(reproduction, tmp_path, chromium):
    """Opens one replay offline in headless chromium and checks the screenshot shows the robot:
    the trunk's orange and the arm's blue (models.robots.robot.COLOURS), not a blank page."""
    browser = chromium
    out, _ = reproduction
    shot = tmp_path / "shot.png"
    cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic",
           f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=8000", "--window-size=800,600",
           f"--screenshot={shot}", (out / "replays" / "sand_1.html").as_uri()]
    subprocess.run(cmd, capture_output=True, timeout=120, check=False)
    assert shot.is_file(), "chromium wrote no screenshot"
    from matplotlib.image import imread

    img = imread(shot)[..., :3]  # floats in [0, 1]
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    orange = (r > 0.75) & (g > 0.3) & (g < 0.65) & (b < 0.35)
    blue = (b > 0.5) & (r < 0.3) & (g < 0.5)
    n = img.shape[0] * img.shape[1]
    # Measured: ~0.7 % of the pixels are trunk orange and ~0.6 % arm blue at 800 x 600.
    assert orange.sum() > 0.002 * n, f"no trunk in the screenshot ({orange.sum()} orange pixels)"
    assert blue.sum() > 0.001 * n, f"no arm in the screenshot ({blue.sum()} blue pixels)"


def test_a_case_made_by_other_code_is_rerun_and_one_made_by_this_code_is_kept(tmp_path):
    """Results are never stale: each outcome JSON carries the code_version that made it; on
    resume a case whose recorded code_version differs is rerun (and the run says so), one whose
    code_version matches is kept."""
    import dataclasses
    import io

    from locosoil.diagrams.experiments.provenance import code_version
    from locosoil.diagrams.experiments.reproduce import CaseJsonPath, FinishedOutcome

    by_name = {c.name: c for c in TableIIICases()}
    cases = [dataclasses.replace(by_name[n], scenario=dataclasses.replace(by_name[n].scenario, duration=0.1))
             for n in ("sand_1", "gravel_1")]
    first = RunCases(cases, tmp_path, replay=False, figures=False, stream=io.StringIO())
    assert {r["code_version"] for r in first} == {code_version()}
    assert code_version().startswith("0.1.0+src.") and len(code_version().split(".")[-1]) == 12
    # Make gravel_1's outcome look as if other code had made it; sand_1 stays as it is.
    path = CaseJsonPath(tmp_path, "gravel_1")
    stale = json.loads(path.read_text())
    stale["code_version"] = "0.1.0+src.000000000000"
    path.write_text(json.dumps(stale))
    assert FinishedOutcome(tmp_path, cases[1]) == (None, "code")
    assert FinishedOutcome(tmp_path, cases[0])[1] is None
    stream = io.StringIO()
    again = RunCases(cases, tmp_path, replay=False, figures=False, stream=stream)
    log = stream.getvalue()
    assert "resuming: 1 of 2" in log and "rerunning 1 case(s) made by other code" in log
    assert "] gravel_1" in log and "] sand_1" not in log  # only the stale case ran again
    assert again[0] == first[0]  # kept: the same dict, wall time included
    assert json.loads(path.read_text())["code_version"] == code_version()


def test_the_code_version_sees_a_change_of_source(tmp_path):
    """The source hash changes with a file's contents and its name, and not otherwise."""
    from locosoil.diagrams.experiments.provenance import source_hash

    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "m.py").write_text("x = 1\n")
    (tmp_path / "a" / "notes.txt").write_text("not source\n")
    h = source_hash({"systems": tmp_path / "a"})
    assert source_hash({"systems": tmp_path / "a"}) == h
    (tmp_path / "a" / "notes.txt").write_text("still not source\n")
    assert source_hash({"systems": tmp_path / "a"}) == h
    (tmp_path / "a" / "m.py").write_text("x = 2\n")
    assert source_hash({"systems": tmp_path / "a"}) != h
    (tmp_path / "a" / "m.py").write_text("x = 1\n")
    (tmp_path / "a" / "m.py").rename(tmp_path / "a" / "n.py")
    assert source_hash({"systems": tmp_path / "a"}) != h
