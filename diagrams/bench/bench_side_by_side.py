"""Real-time factors measured side by side: diagrams advanced in turns, a chunk of simulated time
each, so that every chunk of one runs in the same seconds of the machine as the chunk of the
other beside it. This machine's speed drifts within a run (measured: a plant-only floor of 9.6x
and 13.3x in one bench run, two minutes apart; identical runs up to 2x apart), so a loop's figure
over a floor measured at another moment moves with the drift; over paired chunks, much less.

`FloorDiagram` is the bench's (a): the plant with the PD baseline holding the standing pose, no
soil (the robot falls freely: the plant's step and one Python LeafSystem).
"""

import time

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from locosoil.diagrams.builders.blas_threads import OneBlasThread
from locosoil.diagrams.scenario.schema import PAPER_TIME_STEP
from locosoil.models.robots.robot import ACTUATED_JOINTS, AddRobot, RobotGeometry
from locosoil.systems.control.joint_pd_controller import JointPdController, JointPdParams, StaticBalance

CHUNK = 0.2  # s of simulated time per turn: half a trot's period; a floor's turn takes ~20 ms here


def FloorDiagram(time_step: float = PAPER_TIME_STEP):
    """(a)'s diagram (see the module docstring)."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=time_step, use_sampled_output_ports=False), builder)
    AddRobot(plant)
    plant.Finalize()
    tau_ff, _ = StaticBalance(plant, plant.CreateDefaultContext())
    pd = builder.AddSystem(JointPdController(plant, JointPdParams(), tau_ff))
    pd.set_name("joint_pd_controller")
    q0 = RobotGeometry().standing_positions()
    desired = builder.AddSystem(ConstantVectorSource(np.array([q0[n] for n in ACTUATED_JOINTS])))
    desired.set_name("standing_pose")
    builder.Connect(desired.get_output_port(), pd.GetInputPort("desired_joint_positions"))
    builder.Connect(plant.get_state_output_port(), pd.GetInputPort("state"))
    builder.Connect(pd.GetOutputPort("actuation"), plant.get_actuation_input_port())
    diagram = builder.Build()
    diagram.set_name("floor")
    return diagram


def SideBySide(diagrams, duration: float, start: float = 0.0, chunk: float = CHUNK) -> list:
    """Per diagram, its real-time factor from `start` to `start + duration` s (each first advanced
    to `start` and Initialized, untimed), the diagrams taking turns of `chunk` s; one BLAS thread,
    as the loops run in the CLI."""
    sims = [Simulator(d) for d in diagrams]
    walls = np.zeros(len(sims))
    with OneBlasThread():
        for sim in sims:
            sim.Initialize()
            sim.AdvanceTo(start)
        t = start
        while t < start + duration - 1e-9:
            t = min(t + chunk, start + duration)
            for k, sim in enumerate(sims):
                t0 = time.perf_counter()
                sim.AdvanceTo(t)
                walls[k] += time.perf_counter() - t0
    return [duration / w if w > 0 else float("inf") for w in walls]
