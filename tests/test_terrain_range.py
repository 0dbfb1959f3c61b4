"""The trunk's range to the ground (systems/sensing/terrain_range.py) and the EKF's row that reads
it (systems/sensing/trunk_state_estimator.py, `trunk_height_above_ground`)."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from locosoil.models.ground.height_map import BuildHeightMap
from locosoil.systems.sensing.terrain_range import RangeParams, TerrainRangeSensor
from locosoil.systems.sensing.terrain_view import height

from tests.test_ekf_walking_feet import NQ, NV, PERIOD, X_GROUP, _estimator, _set


def _samples(ground, params, x, seed=3, n=400):
    sensor = TerrainRangeSensor(NQ, NV, ground, params, seed)
    ctx = sensor.CreateDefaultContext()
    sensor.GetInputPort("state").FixValue(ctx, x)
    sim = Simulator(sensor, ctx)
    out = []
    for k in range(n):
        sim.AdvanceTo(k * params.period + 1e-9)
        out.append(sensor.GetOutputPort("trunk_height_above_ground").Eval(ctx).copy())
    return np.array(out)


def test_the_range_is_the_trunks_height_above_the_true_ground_with_its_noise():
    """On a 10 deg slope, the trunk at (1.3, 0.2, 0.9) m: without noise each sample is z - h(x, y)
    exactly, stamped with its time (one per period); with 5 mm of noise, 400 samples' mean is
    within 4 sigma / sqrt(400) = 1 mm of it and their spread within 15 % of 5 mm; the same seed
    draws the same samples (the noise is seeded by the sample's index, in the Context)."""
    ground = BuildHeightMap((-1.0, 4.0), (-1.0, 1.0), 0.02, slope=(10.0, 0.0, (0.5, 0.0), 3.0))
    x = np.zeros(NQ + NV)
    x[0], x[4:7] = 1.0, [1.3, 0.2, 0.9]
    h = 0.9 - height(ground, 1.3, 0.2)
    assert height(ground, 1.3, 0.2) == pytest.approx(0.8 * np.tan(np.radians(10.0)), rel=1e-6)
    exact = _samples(ground, RangeParams(noise=0.0, period=0.02), x, n=5)
    assert np.all(exact[:, 0] == h) and np.allclose(exact[:, 1], 0.02 * np.arange(5), atol=1e-12)
    noisy = _samples(ground, RangeParams(noise=0.005, period=0.02), x)
    e = noisy[:, 0] - h
    assert abs(e.mean()) < 1e-3 and abs(e.std() - 0.005) < 0.15 * 0.005
    assert np.array_equal(_samples(ground, RangeParams(noise=0.005, period=0.02), x, n=20)[:, 0], noisy[:20, 0])


def _shifted(dz: float):
    """A standing, walking-mode EKF settled on its still feet, then its whole estimate (trunk and
    feet) moved up by dz (m), as when the feet sank unseen, the trunk's height known to 20 mm."""
    est, ctx, sim, x = _estimator(forces=True)
    sim.AdvanceTo(0.2)
    xe = ctx.get_discrete_state(X_GROUP).value().copy()
    xe[12:22:3] += dz  # the feet's z (the state's f block starts at 10)
    ctx.get_mutable_discrete_state(X_GROUP).SetFromVector(xe)
    _set(ctx, dp=[0.0, 0.0, dz], sigma_z=0.02)
    return est, ctx, sim, x


def test_the_estimator_takes_each_range_sample_once():
    """The EKF's whole estimate 20 mm high (trunk and still feet): a range sample of the true
    height pulls the trunk down in the update that takes it. The still feet's rows (2 mm, the feet
    known to under a millimetre) hold the trunk to them, so one sample (12 mm) moves it 0.18 mm
    (bound 0.05-1 mm) and 50 a second undo the error in seconds; a sample with no time (NaN) is
    not taken (the estimate stays to 1e-12). Held at the next updates a sample is not taken
    again: over 5 more updates the feet pull the trunk back up (0.07 mm), where 5 new samples
    pull it 0.4 mm further down (bound: 0.2 mm below the held run's)."""
    runs = {}
    for name in ("none", "held", "new"):
        est, ctx, sim, x = _shifted(0.02)
        t0 = ctx.get_time()
        est.GetInputPort("trunk_height_above_ground").FixValue(ctx, [x[6], np.nan if name == "none" else t0])
        sim.AdvanceTo(t0 + PERIOD)
        z1 = ctx.get_discrete_state(X_GROUP).value()[2]
        for k in range(1, 6):
            if name == "new":
                est.GetInputPort("trunk_height_above_ground").FixValue(ctx, [x[6], t0 + k * PERIOD])
            sim.AdvanceTo(t0 + (k + 1) * PERIOD)
        runs[name] = (z1 - x[6], ctx.get_discrete_state(X_GROUP).value()[2] - x[6])
    assert abs(runs["none"][0] - 0.02) < 1e-12 and abs(runs["none"][1] - 0.02) < 1e-12, runs
    assert 5e-5 < 0.02 - runs["held"][0] < 1e-3, runs
    assert runs["held"][1] > runs["held"][0] and runs["new"][1] < runs["held"][1] - 2e-4, runs
