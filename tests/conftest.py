"""Shared fixtures: the robot in a plant; the `--update-goldens` flag."""

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from locosoil.models.robot import AddRobot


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
