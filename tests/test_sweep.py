"""Sweeps: the cases, a sweep killed mid-run and resumed, a worker that dies, the Dask executor."""

import io
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from locosoil.diagrams.experiments.reproduce import CRASH_ONCE_ENV, RunCases
from locosoil.diagrams.experiments.sweep import RunSweep, SweepCases

pytestmark = pytest.mark.slow

# Outcome fields that a rerun must reproduce exactly (the simulation is deterministic); wall
# times, real-time factors and solve times are measurements and differ between runs.
DETERMINISTIC = ("terrain", "target", "ee_final", "error_abs", "error_norm", "settle_time", "trunk_tilt_max_deg",
                 "trunk_height_change", "foot_slip_max", "sinkage_max", "mpc_fallbacks", "success", "failure")


def test_sweep_cases_cover_the_product_and_are_seeded():
    cases = SweepCases(["sand", "gravel"], 3, seed=5, pushes=[10.0, 20.0], payloads=[1.0])
    assert len(cases) == 2 * 3 * 2 * 1
    assert cases[0].name == "sand_t1_push10_payload1" and cases[1].name == "sand_t1_push20_payload1"
    again = SweepCases(["sand", "gravel"], 3, seed=5, pushes=[10.0, 20.0], payloads=[1.0])
    assert [c.scenario for c in cases] == [c.scenario for c in again]
    d = np.array(cases[0].scenario.push.direction)
    assert d[2] == 0.0 and np.linalg.norm(d) == pytest.approx(1.0)
    assert len({c.name for c in cases}) == len(cases)


def _sweep_cmd(out):
    return [sys.executable, "-m", "locosoil.diagrams.cli.main", "sweep", "--terrains", "sand", "--random-targets", "6",
            "--duration", "0.8", "--workers", "1", "--seed", "3", "--out", str(out)]


def _outcomes(out):
    rows = {}
    for f in sorted((out / "cases").glob("*.json")):
        d = json.loads(f.read_text())
        rows[d["case"]] = {k: d[k] for k in DETERMINISTIC}
    return rows


def test_a_killed_sweep_resumes_to_the_uninterrupted_result(tmp_path):
    killed, clean = tmp_path / "killed", tmp_path / "clean"
    p = subprocess.Popen(_sweep_cmd(killed), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline and len(list((killed / "cases").glob("*.json"))) < 2:
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGKILL)  # the sweep and its worker, mid-run
    p.wait()
    finished_before = len(list((killed / "cases").glob("*.json")))
    assert 2 <= finished_before < 6, "the sweep must be killed with cases still to run"
    r = subprocess.run(_sweep_cmd(killed), capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert f"resuming: {finished_before} of 6" in r.stderr
    assert r.stderr.count("] sand_t") == 6 - finished_before  # only the rest ran
    r = subprocess.run(_sweep_cmd(clean), capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    a, b = _outcomes(killed), _outcomes(clean)
    assert sorted(a) == sorted(b) and len(a) == 6  # nothing lost, nothing duplicated
    assert a == b
    summary = json.loads((killed / "sweep_summary.json").read_text())
    assert summary["all"]["cases"] == 6
    assert not list((killed / "cases").glob("*.tmp"))  # no half-written file is left as a result


def test_a_dead_worker_rebuilds_the_pool_and_loses_no_case(tmp_path, monkeypatch):
    cases = SweepCases(["sand"], 3, seed=1, duration=0.3)
    monkeypatch.setenv(CRASH_ONCE_ENV, cases[1].name)  # that case kills its worker the first time
    stream = io.StringIO()
    rows = RunCases(cases, tmp_path, workers=2, replay=False, figures=False, stream=stream, in_process=False)
    assert "a worker process died: rebuilding the pool" in stream.getvalue()
    assert [r["case"] for r in rows] == [c.name for c in cases]
    assert all(not r.get("error") for r in rows)
    assert (tmp_path / f".crashed_{cases[1].name}").is_file()


def test_dask_executor_runs_a_4_case_sweep_on_a_2_worker_local_cluster(tmp_path):
    try:
        import distributed  # noqa: F401
    except ImportError:
        if os.environ.get("LOCOSOIL_REQUIRE_TOOLS"):
            pytest.fail("dask.distributed is not installed (the dask extra)")
        pytest.skip("dask.distributed is not installed")
    cases = SweepCases(["sand", "loose_clay"], 2, seed=2, duration=0.3)
    rows, summary = RunSweep(cases, tmp_path, executor="dask", workers=2, stream=io.StringIO())
    assert len(rows) == 4 and all(not r.get("error") for r in rows)
    # The summary against the rows, computed here by hand (not by SummarizeSweep again): counts,
    # successes, and each terrain's median and max error of its two cases.
    assert summary["all"]["cases"] == 4 and summary["all"]["errors"] == 0
    assert summary["all"]["succeeded"] == sum(1 for r in rows if r["success"])
    for t in ("sand", "loose_clay"):
        errs = sorted(r["error_norm"] for r in rows if r["terrain"] == t)
        stats = summary["terrains"][t]
        assert stats["cases"] == 2 and len(errs) == 2
        assert stats["error_norm"]["max"] == errs[1]
        assert stats["error_norm"]["p50"] == pytest.approx(0.5 * (errs[0] + errs[1]), rel=1e-12)
    assert summary["all"]["error_norm"]["max"] == max(r["error_norm"] for r in rows)
    assert json.loads((tmp_path / "sweep_summary.json").read_text()) == summary  # what was written
    assert (tmp_path / "figures" / "sweep_errors.png").is_file()
    # The same cases in this process give the same outcomes: the executor changes nothing.
    local = RunCases(cases[:1], tmp_path / "local", replay=False, figures=False, stream=io.StringIO())
    assert {k: local[0][k] for k in DETERMINISTIC} == {k: rows[0][k] for k in DETERMINISTIC}
