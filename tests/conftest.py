"""Shared fixtures: the robot in a plant; the `--update-goldens` flag; headless chromium."""

import os
import shutil

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from locosoil.models.robots.robot import AddRobot


def pytest_addoption(parser):
    parser.addoption(
        "--update-goldens",
        action="store_true",
        default=False,
        help="rewrite tests/goldens/*.json from this run's outcomes (keeps their tolerances); "
        "never done otherwise",
    )


@pytest.fixture(scope="session")
def update_goldens(request):
    return request.config.getoption("--update-goldens")


@pytest.fixture(scope="session")
def robot_plant():
    """A continuous plant with the robot in its standing pose (finalized)."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.0), builder)
    AddRobot(plant)
    plant.Finalize()
    return plant


@pytest.fixture()
def rng():
    return np.random.default_rng(20261212)


@pytest.fixture()
def chromium():
    """The path of a chromium binary; the test is skipped without one (failed where CI has
    installed it: LOCOSOIL_REQUIRE_TOOLS)."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    if os.environ.get("LOCOSOIL_REQUIRE_TOOLS"):
        pytest.fail("chromium is not installed (.ci/run installs it)")
    pytest.skip("chromium is not installed")


@pytest.fixture()
def example_robot_data():
    """example-robot-data's install root (the `robots` extra, which the README's commands install);
    the test is skipped without it (failed under LOCOSOIL_REQUIRE_TOOLS)."""
    import importlib.metadata

    try:
        return importlib.metadata.distribution("example-robot-data").locate_file("")
    except importlib.metadata.PackageNotFoundError:
        if os.environ.get("LOCOSOIL_REQUIRE_TOOLS"):
            pytest.fail("example-robot-data is not installed (the `robots` extra; `make` installs it)")
        pytest.skip("example-robot-data is not installed")
