"""Shared fixtures: the robot in a plant, the station on sand."""

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from locosoil.models.robot import AddRobot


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
