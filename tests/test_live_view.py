"""The live view: `locosoil stand --meshcat` prints Meshcat's URL and paces the run at real time;
headless chromium loads that page from localhost while the run is going and draws the robot."""

import re
import subprocess
import sys
import time

import pytest

pytestmark = pytest.mark.slow


def test_meshcat_page_loads_from_localhost_during_a_run(tmp_path, chromium):
    browser = chromium
    duration = 8.0  # s at real time: long enough for the browser to load the page mid-run
    run = subprocess.Popen([sys.executable, "-m", "locosoil.diagrams.cli", "stand", "--terrain", "sand",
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
        shot = tmp_path / "live.png"
        # --timeout (5 s of real time, then the screenshot), not --virtual-time-budget: the live
        # page streams over its websocket without end, and with a virtual-time budget chromium
        # hung past 60 s in 1 of 3 runs (measured; 0 of 10 with --timeout).
        cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
               "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic",
               f"--user-data-dir={tmp_path / 'profile'}", "--timeout=5000", "--window-size=800,600",
               f"--screenshot={shot}", url]
        subprocess.run(cmd, capture_output=True, timeout=60, check=False)
        assert run.poll() is None, "the run ended before the page was loaded: not a live view"
        assert shot.is_file(), "chromium wrote no screenshot"
        from matplotlib.image import imread

        img = imread(shot)[..., :3]
        r, g, b = img[..., 0], img[..., 1], img[..., 2]
        n = img.shape[0] * img.shape[1]
        orange = (r > 0.75) & (g > 0.3) & (g < 0.65) & (b < 0.35)  # the trunk (models.robot.COLOURS)
        blue = (b > 0.5) & (r < 0.3) & (g < 0.5)  # the arm
        # Measured: ~0.7 % trunk orange and ~0.5 % arm blue in the live page at 800 x 600.
        assert orange.sum() > 0.002 * n and blue.sum() > 0.001 * n, "the live page shows no robot"
        rest = run.communicate(timeout=120)[0]
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 0, rest
    # Paced at real time: the printed real-time factor is about 1 (not the free-running ~3).
    rtf = float(re.search(r"real-time factor ([\d.]+)", rest).group(1))
    assert 0.8 <= rtf <= 1.05
