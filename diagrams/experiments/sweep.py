"""Monte Carlo sweeps: random targets x terrains x disturbances, on a local process pool or a
Dask cluster, resumable.

`SweepCases(...)` makes the cases (plain Scenario dataclasses, so they pickle); `RunSweep(...)`
runs them through `reproduce.RunCases` on the chosen executor and writes, beside each case's
`cases/<case>.json` (atomic, written as it finishes), `sweep.csv`, `sweep_summary.json`,
`sweep_summary.md` and `figures/sweep_errors.png`. Rerun the same command with the same
directory and finished cases are kept: an interrupted sweep resumes where it stopped.

Executors: "process" (default), a concurrent.futures.ProcessPoolExecutor of spawned processes,
rebuilt with the pending cases resubmitted if a worker dies; "dask", a dask.distributed Client's
`get_executor(pure=False)` (pure=False: identical calls are still run, not cached) on the
scheduler at `scheduler`, or on a LocalCluster of `workers` single-threaded worker processes
when no address is given. Dask comes from the optional extra `locosoil[dask]`.
"""

import itertools
import json
import math
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from locosoil.diagrams.scenario.schema import Push, Scenario, StateNoise
from locosoil.diagrams.scenario.realism import RealismPreset
from locosoil.diagrams.experiments.table_iii import CASE_DURATION, RandomTargets, ReachCase
from locosoil.models.errors import ParameterError
from locosoil.models.soils.terrains import TERRAIN_NAMES, SOFT_TERRAINS

EXECUTORS = ("process", "dask")
PUSH_TIME = 2.5  # s, after the reach has settled (1.35 s)


def SweepCases(
    terrains: Sequence[str] = SOFT_TERRAINS,
    random_targets: int = 10,
    seed: int = 0,
    pushes: Sequence[float] = (),
    payloads: Sequence[float] = (),
    noises: Sequence[float] = (),
    duration: float = CASE_DURATION,
    realism: str = "ideal",
) -> list:
    """The cases of a sweep: every terrain x every random target x every combination of the
    disturbance values given (an empty list: that disturbance is off). A push acts at 2.5 s in a
    horizontal direction drawn per target from `seed`; `realism` the robot's preset (its draws seeded
per case); a noise value is the sigma of both the
    position (m, rad) and velocity (m/s, rad/s) noise. Names: `<terrain>_t<k>[_push<v>]...`."""
    for t in terrains:
        if t not in TERRAIN_NAMES:
            raise ParameterError(f"--terrains {t!r} is unknown: allowed {', '.join(TERRAIN_NAMES)}")
    for label, values, hi in (("push", pushes, 1000.0), ("payload", payloads, 20.0), ("noise", noises, 1.0)):
        for v in values:
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0.0 <= v <= hi):
                raise ParameterError(f"--{label} {v!r} is out of range: allowed 0 to {hi:g}")
    targets = RandomTargets(random_targets, seed)
    rng = np.random.default_rng([seed, 1])
    angles = rng.uniform(0.0, 2.0 * math.pi, size=len(targets))
    cases = []
    width = len(str(max(1, len(targets))))
    for t in terrains:
        for k, (p, a) in enumerate(zip(targets, angles), start=1):
            for push, payload, noise in itertools.product(pushes or [None], payloads or [None], noises or [None]):
                s = Scenario(terrain=t, target=p.tolist(), duration=duration, random_seed=seed * 100003 + k,
                             realism=RealismPreset(realism))
                name = f"{t}_t{k:0{width}d}"
                if push is not None:
                    s.push = Push(impulse=float(push), direction=[math.cos(a), math.sin(a), 0.0], time=PUSH_TIME)
                    name += f"_push{push:g}"
                if payload is not None:
                    s.payload = float(payload)
                    name += f"_payload{payload:g}"
                if noise is not None:
                    s.state_noise = StateNoise(position=float(noise), velocity=float(noise))
                    name += f"_noise{noise:g}"
                cases.append(ReachCase(name, s))
    return cases


class DaskExecutorFactory:
    """A dask.distributed Client's executor; the client (and a LocalCluster, when no scheduler
    address is given) is made on first use and closed by `close()`."""

    kind = "dask"

    def __init__(self, workers: int, scheduler: Optional[str] = None):
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise ParameterError("--executor dask needs dask.distributed: pip install 'locosoil[dask]'") from None
        self.workers, self.scheduler = max(1, int(workers)), scheduler
        self._client = self._cluster = None

    def __call__(self):
        from distributed import Client, LocalCluster

        from locosoil.diagrams.experiments.reproduce import SingleThreadedChildren

        if self._client is None:
            if self.scheduler:
                self._client = Client(self.scheduler, timeout="20s")
            else:
                with SingleThreadedChildren():
                    self._cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                                 dashboard_address=None)
                self._client = Client(self._cluster)
        return self._client.get_executor(pure=False)

    def close(self):
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
        self._client = self._cluster = None


def MakeExecutorFactory(executor: str, workers: int, scheduler: Optional[str] = None):
    from locosoil.diagrams.experiments.reproduce import ProcessExecutorFactory

    if executor not in EXECUTORS:
        raise ParameterError(f"--executor {executor!r} is unknown: allowed {', '.join(EXECUTORS)}")
    if scheduler and executor != "dask":
        raise ParameterError("--scheduler is out of range: allowed only with --executor dask")
    if executor == "dask":
        return DaskExecutorFactory(workers, scheduler)
    return ProcessExecutorFactory(workers)


def SummarizeSweep(rows) -> dict:
    """Success rate and error-norm percentiles (m) per terrain and overall."""
    def stats(rs):
        ok = [r for r in rs if not r.get("error")]
        err = np.array([r["error_norm"] for r in ok], float)
        finite = err[np.isfinite(err)]
        pct = {f"p{q}": (float(np.percentile(finite, q)) if finite.size else None) for q in (50, 90, 99)}
        return {"cases": len(rs), "succeeded": sum(1 for r in rs if r.get("success")),
                "success_rate": (sum(1 for r in rs if r.get("success")) / len(rs)) if rs else None,
                "errors": sum(1 for r in rs if r.get("error")),
                "error_norm": {**pct, "max": float(finite.max()) if finite.size else None}}

    terrains = sorted({r["terrain"] for r in rows}, key=lambda t: TERRAIN_NAMES.index(t) if t in TERRAIN_NAMES else 99)
    return {"all": stats(rows), "terrains": {t: stats([r for r in rows if r["terrain"] == t]) for t in terrains},
            "failed_cases": [r["case"] for r in rows if not r.get("success")]}


def SummaryText(summary: dict) -> str:
    def mm(x):
        return "-" if x is None else f"{1e3 * x:.2e}"

    lines = [f"{'terrain':<14}{'cases':>7}{'success':>9}{'rate':>8}{'p50 (mm)':>11}{'p90 (mm)':>11}"
             f"{'p99 (mm)':>11}{'max (mm)':>11}"]
    for name, s in [*summary["terrains"].items(), ("all", summary["all"])]:
        e = s["error_norm"]
        rate = "-" if s["success_rate"] is None else f"{100 * s['success_rate']:.1f}%"
        lines.append(f"{name:<14}{s['cases']:>7}{s['succeeded']:>9}{rate:>8}{mm(e['p50']):>11}{mm(e['p90']):>11}"
                     f"{mm(e['p99']):>11}{mm(e['max']):>11}")
    return "\n".join(lines)


def RunSweep(cases, out_dir, executor: str = "process", workers: int = 2, scheduler: Optional[str] = None,
             resume: bool = True, figures: bool = False, stream=None) -> tuple:
    """Runs a sweep; returns (rows, summary). Writes the files listed in the module docstring."""
    import sys

    from locosoil.analysis.figures import plots

    from locosoil.analysis.reports import report
    from locosoil.diagrams.experiments.reproduce import AtomicWrite, RunCases

    out_dir = Path(out_dir)
    factory = MakeExecutorFactory(executor, workers, scheduler)
    try:
        rows = RunCases(cases, out_dir, workers=workers, replay=False, figures=figures, resume=resume,
                        stream=stream or sys.stderr, executor_factory=factory, in_process=False)
    finally:
        factory.close()
    summary = SummarizeSweep(rows)
    report.WriteCsv([r for r in rows if not r.get("error")], out_dir / "sweep.csv")
    AtomicWrite(out_dir / "sweep_summary.json", json.dumps(summary, indent=2))
    AtomicWrite(out_dir / "sweep_summary.md", "# Sweep summary\n\n```\n" + SummaryText(summary) + "\n```\n")
    plots.SaveFigure(plots.PlotSweepErrors(rows), out_dir / "figures" / "sweep_errors.png")
    return rows, summary
