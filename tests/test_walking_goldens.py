"""Walking goldens: one short walk per gait per soft soil (stand 0.5 s, a
1 s ramp, then 1.5 s steady for trot and pace, 3 s for the slower walk), their outcomes against tests/goldens/walking.json with the
tolerance of each field and why. Rewritten only on purpose: pytest --update-goldens.

Every gait on every soft soil is here (pace and walk on gravel, missing until the soil's damper
branch was taken where the step ends, hold since).
"""

import concurrent.futures
import json
import multiprocessing
import os
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

GOLDENS = Path(__file__).parent / "goldens" / "walking.json"
CASES = {  # name: (gait, terrain, forward speed m/s)
    "trot_gravel": ("trot", "gravel", 0.5), "trot_sand": ("trot", "sand", 0.5),
    "trot_compact_clay": ("trot", "compact_clay", 0.5), "trot_loose_clay": ("trot", "loose_clay", 0.5),
    "pace_gravel": ("pace", "gravel", 0.3), "pace_sand": ("pace", "sand", 0.3), "pace_compact_clay": ("pace", "compact_clay", 0.3),
    "pace_loose_clay": ("pace", "loose_clay", 0.3), "walk_gravel": ("walk", "gravel", 0.15),
    "walk_sand": ("walk", "sand", 0.15),
    "walk_compact_clay": ("walk", "compact_clay", 0.15),
    "walk_loose_clay": ("walk", "loose_clay", 0.15),
}
DURATION = {"trot": 3.5, "pace": 3.5, "walk": 5.0}  # s: at least 3 gait periods of steady walking
TOLERANCES = {  # field: (abs, rel, why)
    "distance_travelled": (0.01, 0.0, "m; the trunk's path, moved only by a changed gait or controller"),
    "mean_speed": (0.005, 0.0, "m/s over the 1.5 s steady part: 1 % of the trot's command"),
    "velocity_rms_error": (0.005, 0.0, "m/s, the achieved velocity against the command per sample (not "
                                       "the integrated reference): 0.09 trotting, 0.17 pacing (it rocks "
                                       "sideways), 0.04 walking"),
    "heading_error_deg": (0.5, 0.0, "deg; the drift of a straight walk, ~0 when nothing is asymmetric"),
    "trunk_height_rms_error": (0.002, 0.0, "m; the trunk's bob over the steady part, a few mm"),
    "trunk_tilt_max_deg": (0.3, 0.2, "deg; a transient peak of ~1 deg, sensitive to touchdown timing"),
    "foot_slip_max": (0.003, 0.3, "m per stance; mm of anchor stretch and slip, the most sensitive figure"),
    "sinkage_max": (2e-4, 0.2, "m; the touchdown impacts' peak penetration"),
    "fell": (0, 0.0, "bool: a case that falls is a regression"),
    "success": (0, 0.0, "bool: every listed case succeeds (no fall, tilt <= 10 deg, |speed error| <= 10 %)"),
}


def _run(name):
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    from locosoil.diagrams.scenario.schema import Scenario
    from locosoil.diagrams.builders.walking import RunWalk, WalkPlan

    gait, terrain, speed = CASES[name]
    walk, _ = WalkPlan(gait, speed, duration=DURATION[gait])
    r, _ = RunWalk(Scenario(terrain=terrain, duration=DURATION[gait]), walk)
    return name, r.to_json()


@pytest.fixture(scope="module")
def walks():
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
        return dict(pool.map(_run, CASES))


def _close(ours, golden, abs_tol, rel_tol):
    if isinstance(golden, bool) or abs_tol == 0 and rel_tol == 0:
        return ours == golden
    return abs(ours - golden) <= abs_tol + rel_tol * abs(golden)


def test_walking_golden_outcomes(walks, update_goldens):
    if update_goldens:
        data = {"about": __doc__.strip().splitlines()[0], "duration": DURATION,
                "tolerances": {k: {"abs": a, "rel": r, "why": w} for k, (a, r, w) in TOLERANCES.items()},
                "cases": {n: {k: walks[n][k] for k in TOLERANCES} for n in CASES}}
        GOLDENS.write_text(json.dumps(data, indent=1) + "\n")
        pytest.skip("goldens rewritten")
    golden = json.loads(GOLDENS.read_text())
    assert set(golden["cases"]) == set(CASES)
    failures = []
    for name in CASES:
        for field, (a, r, _) in TOLERANCES.items():
            ours, ref = walks[name][field], golden["cases"][name][field]
            if not _close(ours, ref, a, r):
                failures.append(f"{name} {field}: ours {ours} golden {ref} (+-{a} + {r} rel)")
    assert not failures, "\n".join(failures)


def test_every_golden_walk_holds_its_speed(walks):
    for name, (gait, terrain, speed) in CASES.items():
        w = walks[name]
        assert not w["fell"] and w["success"], (name, w["failure"])
        assert abs(w["mean_speed"] - speed) <= 0.05 * speed, name  # the 5 %
