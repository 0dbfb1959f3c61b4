"""The live view: `locosoil stand --meshcat` prints Meshcat's URL and paces the run at real time;
headless chromium loads that page from localhost while the run is going and draws the robot."""

import re
import subprocess
import sys
import time

import pytest

pytestmark = pytest.mark.slow


def _robot_pixels(shot):
    """(trunk-orange pixels, arm-blue pixels, all pixels) of a screenshot."""
    from matplotlib.image import imread

    img = imread(shot)[..., :3]
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    orange = (r > 0.75) & (g > 0.3) & (g < 0.65) & (b < 0.35)  # the trunk (models.robots.robot.COLOURS)
    blue = (b > 0.5) & (r < 0.3) & (g < 0.5)  # the arm
    return int(orange.sum()), int(blue.sum()), img.shape[0] * img.shape[1]


def test_meshcat_page_loads_from_localhost_during_a_run(tmp_path, chromium):
    browser = chromium
    duration = 15.0  # s at real time: the browser polls the page mid-run for up to 12 s of it
    run = subprocess.Popen([sys.executable, "-m", "locosoil.diagrams.cli.main", "stand", "--terrain", "sand",
                            "--duration", str(duration), "--meshcat", "--realtime-rate", "1.0"],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        url, t_start = None, time.time()
        for line in run.stdout:
            m = re.search(r"meshcat: (http://localhost:\d+)", line)
            if m:
                url = m.group(1)
                break
            assert time.time() - t_start < 60, "no Meshcat URL printed"
        assert url is not None
        # Poll: a screenshot after 3 s of real time, again until the robot is drawn or 12 s of the
        # run have passed (on a loaded machine the page once had not drawn the robot within one
        # fixed 5 s: 78 trunk pixels of the 960 needed). --timeout, not --virtual-time-budget:
        # the live page streams over its websocket without end, and with a virtual-time budget
        # chromium hung past 60 s in 1 of 3 runs (measured; 0 of 10 with --timeout).
        t_url, tries, drawn = time.time(), [], False
        while not drawn and time.time() - t_url < 12.0:
            assert run.poll() is None, "the run ended before the page was drawn: not a live view"
            shot = tmp_path / f"live{len(tries)}.png"
            cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                   "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic",
                   f"--user-data-dir={tmp_path / 'profile'}", "--timeout=3000", "--window-size=800,600",
                   f"--screenshot={shot}", url]
            subprocess.run(cmd, capture_output=True, timeout=60, check=False)
            assert shot.is_file(), "chromium wrote no screenshot"
            orange, blue, n = _robot_pixels(shot)
            tries.append((orange, blue))
            # Measured: ~0.7 % trunk orange and ~0.5 % arm blue in the live page at 800 x 600.
            drawn = orange > 0.002 * n and blue > 0.001 * n
        assert drawn, f"the live page shows no robot after {len(tries)} screenshots (orange, blue px): {tries}"
        rest = run.communicate(timeout=120)[0]
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 0, rest
    # Paced at real time: the printed real-time factor is at most about 1 (not the free-running ~3
    # of a machine whose plant-only floor runs 11x). How close to 1 it comes is the machine's speed,
    # a benchmark's figure, not this test's: on a 2-core machine whose floor ran 4x, under the
    # test suite's load, the paced stand ran at 0.46.
    rtf = float(re.search(r"real-time factor ([\d.]+)", rest).group(1))
    assert 0.0 < rtf <= 1.05
