"""`Reproduce`: run reach cases in parallel processes and write the reproduction directory.

Layout of the output directory (default `results/`):
- `cases/<case>.json`: one case's outcome (ReachResult's fields, plus `case`, `paper_ee`,
  `paper_error`, the `scenario` as YAML and the `code_version` that made it); written last and
  atomically, so a case whose JSON is there is finished. A rerun with the same directory skips
  finished cases whose scenario and code_version are unchanged (an interrupted reproduction
  resumes and loses nothing); a case made by other code is rerun, and the run says how many.
- `cases/<case>.npz`: its logs (analysis.reports.report.LOG_KEYS);
- `figures/<case>_end_effector.png` (Fig. 5 analogue), `_trunk.png`, `_feet.png`;
- `replays/<case>.html`: a self-contained Meshcat replay;
- `table_III.csv`, `table_III.md`, `figures/error_summary.png`, `closed_loop.svg` (and `.dot`).

Workers are spawned processes; each builds its own diagram from the picklable Scenario.
"""

import concurrent.futures
import dataclasses
import json
import multiprocessing
import os
import shutil
import subprocess
import sys
import time
import traceback
from pathlib import Path
from typing import Callable, List, Optional

from pydrake.common.yaml import yaml_dump_typed

from locosoil.diagrams.experiments.provenance import Provenance, code_version
from locosoil.diagrams.experiments.table_iii import ReachCase
from locosoil.diagrams.scenario.schema import Scenario


def AtomicWrite(path: Path, text: str):
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)


def ScenarioText(s: Scenario) -> str:
    return yaml_dump_typed(s)


def CaseJsonPath(out_dir, name: str) -> Path:
    return Path(out_dir) / "cases" / f"{name}.json"


def CaseBase(case: ReachCase) -> dict:
    """The fields that key a case's outcome JSON: its name, task and scenario, and the code that
    made it (`code_version`, `git_commit`)."""
    return {"case": case.name, "task": case.task, "paper_ee": case.paper_ee, "paper_error": case.paper_error,
            "scenario": ScenarioText(case.scenario), **Provenance()}


def FinishedOutcome(out_dir, case: ReachCase) -> tuple:
    """(the stored outcome of `case` or None, why not): None with "missing" (no readable JSON),
    "scenario" (another scenario or task), "error" (the case raised) or "code" (another
    code_version made it); the outcome with None when it finished with this scenario and code."""
    path = CaseJsonPath(out_dir, case.name)
    try:
        d = json.loads(path.read_text())
    except (OSError, ValueError):
        return None, "missing"
    if d.get("scenario") != ScenarioText(case.scenario) or d.get("task") != case.task:
        return None, "scenario"
    if d.get("error"):
        return None, "error"
    if d.get("code_version") != code_version():
        return None, "code"
    return d, None


def LoadFinished(out_dir, case: ReachCase) -> Optional[dict]:
    """The stored outcome of `case` if it finished with the same scenario and code, else None."""
    return FinishedOutcome(out_dir, case)[0]


CRASH_ONCE_ENV = "LOCOSOIL_CRASH_ONCE"  # fault injection for tests: a case name


def _maybe_crash(name: str, out_dir: Path):
    """Fault injection: when $LOCOSOIL_CRASH_ONCE names this case, the worker process dies the
    first time it starts the case (a marker file in out_dir makes it once)."""
    if os.environ.get(CRASH_ONCE_ENV) != name:
        return
    marker = out_dir / f".crashed_{name}"
    if marker.exists():
        return
    marker.parent.mkdir(parents=True, exist_ok=True)
    marker.write_text("crashed once\n")
    os._exit(70)


def RunCase(case: ReachCase, out_dir, replay: bool = True, figures: bool = True) -> dict:
    """Runs one case and writes its files; returns its outcome dict (what its JSON holds).

    An exception inside the run is caught and returned as a failed outcome with `error` set
    (its JSON is written, and a resume reruns it).
    """
    from locosoil.analysis.figures import plots
    from locosoil.analysis.reports import report
    from locosoil.diagrams.builders.closed_loop import RunReach

    out_dir = Path(out_dir)
    _maybe_crash(case.name, out_dir)
    t0 = time.perf_counter()
    base = CaseBase(case)
    try:
        result, logs = RunReach(case.scenario)
        report.SaveLogs(out_dir / "cases" / f"{case.name}.npz", logs)
        if figures:
            arrays = {k: getattr(logs, k) for k in report.LOG_KEYS}
            title = f"{case.name}: {result.terrain}, target {[round(x, 4) for x in result.target]} m"
            fig_dir = out_dir / "figures"
            plots.SaveFigure(plots.PlotEndEffector(arrays, result.target, title), fig_dir / f"{case.name}_end_effector.png")
            plots.SaveFigure(plots.PlotTrunk(arrays, title), fig_dir / f"{case.name}_trunk.png")
            plots.SaveFigure(plots.PlotFeet(arrays, title), fig_dir / f"{case.name}_feet.png")
        if replay:
            from locosoil.diagrams.builders.replay import WriteReplay

            from locosoil.diagrams.scenario.robot import ScenarioRobot

            WriteReplay(out_dir / "replays" / f"{case.name}.html", logs.times, logs.state, result.target,
                        result.terrain, logs.ee, robot=ScenarioRobot(case.scenario))
        d = {**base, **result.to_json()}
    except Exception as e:  # noqa: BLE001  (a case must not take the reproduction down)
        return _error_outcome(case, out_dir, f"{type(e).__name__}: {e}", traceback.format_exc(),
                              time.perf_counter() - t0)
    d["wall_time"] = time.perf_counter() - t0
    AtomicWrite(CaseJsonPath(out_dir, case.name), json.dumps(d, indent=2))
    return d


# The cases' matrices are small (at most 160 x 160): BLAS threads only contend with the other
# workers (measured: one case used 1.5 CPU-s for 0.9 s of wall time with OpenBLAS's default
# threads, 0.87 s with one). Worker processes get one BLAS thread each.
SINGLE_THREAD_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


class SingleThreadedChildren:
    """Context manager: processes started inside it inherit SINGLE_THREAD_ENV (unless the user
    set those variables)."""

    def __enter__(self):
        self._saved = {k: os.environ.get(k) for k in SINGLE_THREAD_ENV}
        for k, v in SINGLE_THREAD_ENV.items():
            os.environ.setdefault(k, v)
        return self

    def __exit__(self, *exc):
        for k, v in self._saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        return False


def PoolResults(fn, items, workers: int):
    """fn(item) for every item on a pool of `workers` spawned processes (one BLAS thread each),
    yielded as they finish (the benchmarks' and reports' runner: walk-matrix, margins, realism)."""
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=max(1, workers), mp_context=ctx) as pool:
        with SingleThreadedChildren():
            futures = [pool.submit(fn, *(item if isinstance(item, tuple) else (item,))) for item in items]
        for f in concurrent.futures.as_completed(futures):
            yield f.result()


def _progress_line(done: int, total: int, d: dict, stream):
    if d.get("error"):
        msg = f"ERROR {d['error']}"
    elif "summary" in d:  # a loco-manipulation case's own line
        msg = d["summary"] + (", ok" if d["success"] else f", FAILED: {d.get('failure')}")
    else:
        why = d.get("failure") or ("tilt > 5 deg" if d["trunk_tilt_max_deg"] > 5.0 else "error > 5 mm")
        msg = f"max |err| {1e3 * max(d['error_abs']):.2e} mm, " + ("ok" if d["success"] else f"FAILED: {why}")
    stream.write(f"[{done:>{len(str(total))}}/{total}] {d['case']:<24} {msg} ({d.get('wall_time', 0.0):.1f} s)\n")
    stream.flush()


class ProcessExecutorFactory:
    """Makes the default executor: a local pool of spawned processes, one BLAS thread each."""

    kind = "process"

    def __init__(self, workers: int):
        self.workers = max(1, int(workers))

    def __call__(self):
        ctx = multiprocessing.get_context("spawn")
        return concurrent.futures.ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx)

    def close(self):
        pass


MAX_POOL_RESTARTS = 3  # a pool whose worker died is rebuilt at most this many times per run


def _error_outcome(case: ReachCase, out_dir, message: str, trace: str = "", wall_time: float = 0.0) -> dict:
    """A case that raised instead of finishing: written (a resume reruns it) and returned."""
    d = {**CaseBase(case), "terrain": case.scenario.terrain, "error": message, "traceback": trace, "success": False, "failure": message, "wall_time": wall_time}
    AtomicWrite(CaseJsonPath(out_dir, case.name), json.dumps(d, indent=2))
    return d


def RunCases(
    cases: List[ReachCase],
    out_dir,
    workers: int = 1,
    replay: bool = True,
    figures: bool = True,
    resume: bool = True,
    stream=None,
    on_result: Optional[Callable[[dict], None]] = None,
    in_process: Optional[bool] = None,
    executor_factory=None,
    runner: Optional[Callable] = None,
) -> List[dict]:
    """Runs `cases` (skipping finished ones when `resume`) and returns their outcome dicts in the
    order of `cases`; each is on disk as soon as it finishes (`cases/<case>.json`, atomic).

    Args:
        workers: processes of the default executor (a local spawned-process pool).
        in_process: run here, one after the other (default: when one worker or one case and no
            executor_factory is given).
        executor_factory: a callable returning a concurrent.futures.Executor (e.g. a Dask
            client's `get_executor(pure=False)`), called again if the executor breaks.
        runner: runner(case, out_dir, replay, figures) -> outcome dict; default RunCase (a reach;
            `loco_suite.RunLocoCase` runs a loco-manipulation case).

    A process pool whose worker dies (BrokenProcessPool) is rebuilt and the cases still pending
    are resubmitted, up to MAX_POOL_RESTARTS times; after that they are recorded as errors. A
    case whose task raised in the executor (e.g. Dask's KilledWorker) is recorded as an error and
    rerun by the next resume. A KeyboardInterrupt stops the executor and re-raises; every case
    finished before it is on disk.
    """
    out_dir = Path(out_dir)
    stream = stream or sys.stderr  # looked up per call: a captured stderr may have been swapped
    results = {}
    todo, stale = [], []
    for c in cases:
        d, why = FinishedOutcome(out_dir, c) if resume else (None, "missing")
        if d is not None:
            results[c.name] = d
        else:
            todo.append(c)
            if why == "code":
                stale.append(c.name)
    total, done = len(cases), len(results)
    if done:
        stream.write(f"resuming: {done} of {total} cases already finished in {out_dir}\n")
    if stale:
        stream.write(f"rerunning {len(stale)} case(s) made by other code (code_version is now "
                     f"{code_version()}): {', '.join(stale[:5])}{' ...' if len(stale) > 5 else ''}\n")

    def finish(d):
        nonlocal done
        done += 1
        results[d["case"]] = d
        _progress_line(done, total, d, stream)
        if on_result:
            on_result(d)

    if in_process is None:
        in_process = executor_factory is None and (workers <= 1 or len(todo) <= 1)
    runner = runner or RunCase
    if in_process:
        for c in todo:
            finish(runner(c, out_dir, replay, figures))
        return [results[c.name] for c in cases]
    factory = executor_factory or ProcessExecutorFactory(min(workers, max(1, len(todo))))
    pending = {c.name: c for c in todo}
    restarts = 0
    while pending:
        executor = factory()
        try:
            with SingleThreadedChildren():  # pool workers start at the first submits
                futures = {executor.submit(runner, c, out_dir, replay, figures): name
                           for name, c in pending.items()}
            for f in concurrent.futures.as_completed(futures):
                name = futures[f]
                try:
                    d = f.result()
                except concurrent.futures.process.BrokenProcessPool:
                    raise
                except Exception as e:  # noqa: BLE001  (the executor lost this task)
                    d = _error_outcome(pending[name], out_dir, f"{type(e).__name__}: {e}")
                pending.pop(name, None)
                finish(d)
        except concurrent.futures.process.BrokenProcessPool:
            restarts += 1
            executor.shutdown(wait=False, cancel_futures=True)
            if restarts > MAX_POOL_RESTARTS:
                for name, c in list(pending.items()):
                    finish(_error_outcome(c, out_dir, "a worker process died (pool restarted "
                                                      f"{MAX_POOL_RESTARTS} times)"))
                pending.clear()
                break
            stream.write(f"a worker process died: rebuilding the pool, resubmitting {len(pending)} "
                         f"pending case(s)\n")
            continue
        except BaseException:
            executor.shutdown(wait=False, cancel_futures=True)
            raise
        executor.shutdown()
    return [results[c.name] for c in cases]


def WriteDiagramSvg(out_dir, scenario: Scenario = Scenario()) -> Optional[Path]:
    """Writes the closed-loop diagram as `closed_loop.dot` and, when Graphviz's `dot` is on the
    PATH, `closed_loop.svg`. Returns the SVG's path, or None without `dot`."""
    from locosoil.diagrams.builders.closed_loop import MakeClosedLoop

    diagram, _, _ = MakeClosedLoop(dataclasses.replace(scenario, duration=0.1))
    out_dir = Path(out_dir)
    dot_path = out_dir / "closed_loop.dot"
    AtomicWrite(dot_path, diagram.GetGraphvizString(max_depth=2))
    dot = shutil.which("dot")
    if dot is None:
        return None
    svg = out_dir / "closed_loop.svg"
    subprocess.run([dot, "-Tsvg", str(dot_path), "-o", str(svg)], check=True, capture_output=True)
    return svg


def WriteReport(rows: List[dict], out_dir) -> dict:
    """table_III.csv, table_III.md and figures/error_summary.png of finished rows."""
    from locosoil.analysis.figures import plots
    from locosoil.analysis.reports import report

    out_dir = Path(out_dir)
    ok = [r for r in rows if not r.get("error")]
    paths = {"csv": report.WriteCsv(ok, out_dir / "table_III.csv")}
    md = out_dir / "table_III.md"
    AtomicWrite(md, "# Table III reproduction: ours beside the paper's\n\n" + report.MarkdownTable(ok))
    paths["md"] = md
    paths["summary"] = plots.SaveFigure(plots.PlotErrorSummary(ok), out_dir / "figures" / "error_summary.png")
    return paths


def DefaultWorkers(n_cases: int) -> int:
    return max(1, min(n_cases, os.cpu_count() or 1))
