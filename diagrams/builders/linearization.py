"""The station's linearization about standing: this module builds what analysis.dynamics.linearization
differentiates.

`StandingEquilibrium(scenario)` finds the operating point by simulating the PD standing baseline
until it is still; `LinearizeStation(scenario)` then rebuilds the station for analysis (the soil's
exact implicit scheme with no state of its own, the feet's anchors fixed where they stand: the
stick regime) and linearizes it with `analysis.dynamics.linearization.LinearizeSystem`.
"""

import dataclasses

import numpy as np

from locosoil.diagrams.builders.blas_threads import OneBlasThread
from locosoil.analysis.dynamics.linearization import LinearModel, LinearizeSystem
from locosoil.diagrams.builders.stand import BuildStandingLoop
from locosoil.diagrams.builders.station import MakeStation

EQUILIBRIUM_SETTLE = 2.0  # s of PD standing before the state is taken as the equilibrium


@dataclasses.dataclass
class Equilibrium:
    x: np.ndarray  # plant state [q; v]
    u: np.ndarray  # actuation (N m)
    anchors: np.ndarray  # 12: [a_x, a_y, slip] per foot


def StandingEquilibrium(scenario, settle: float = EQUILIBRIUM_SETTLE) -> Equilibrium:
    """The PD standing baseline's state, actuation and anchors after `settle` s on the
    scenario's terrain (sinkage = load / K_N there, v ~ 1e-9)."""
    from pydrake.systems.analysis import Simulator

    diagram, _, _ = BuildStandingLoop(dataclasses.replace(scenario, duration=settle, target=None))
    sim = Simulator(diagram)
    with OneBlasThread():
        sim.AdvanceTo(settle)
    root = sim.get_context()
    station = diagram.GetSubsystemByName("station")
    plant = station.GetSubsystemByName("plant")
    soil = station.GetSubsystemByName("soil")
    pd = diagram.GetSubsystemByName("joint_pd_controller")
    x = plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(root)).copy()
    u = pd.GetOutputPort("actuation").Eval(pd.GetMyContextFromRoot(root)).copy()
    return Equilibrium(x, u, soil.anchors(soil.GetMyContextFromRoot(root)))


def MakeAnalysisStation(scenario, equilibrium: Equilibrium):
    """The station as `Linearize` needs it: one discrete state group (the plant's)."""
    return MakeStation(scenario, soil_mobility_refresh_steps=0, soil_fixed_anchors=equilibrium.anchors)


def LinearizeStation(scenario, equilibrium: Equilibrium | None = None) -> LinearModel:
    """The discrete linearization of the station about the standing equilibrium."""
    eq = equilibrium or StandingEquilibrium(scenario)
    station, info = MakeAnalysisStation(scenario, eq)
    plant = station.GetSubsystemByName("plant")
    context = station.CreateDefaultContext()
    plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(context), eq.x)
    station.GetInputPort("actuation").FixValue(context, eq.u)
    return LinearizeSystem(station, context, x0=eq.x.copy(), u0=eq.u.copy())
