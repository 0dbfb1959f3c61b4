"""Linearizations of the station (plant + soil, no controller) about its standing equilibrium.

`StandingEquilibrium(scenario)` finds the operating point by simulating the PD standing baseline
until it is still; `LinearizeStation(scenario)` then rebuilds the station for analysis (the soil's
exact implicit scheme with no state of its own, the feet's anchors fixed where they stand: the
stick regime) and calls Drake's `Linearize`, which converts the station to AutoDiffXd
(SoilContactForce is a TemplateSystem) and differentiates one discrete step of the plant:
    x[n+1] = A x[n] + B u[n],   y = C x + D u,   x = [q; v] (49), u = actuation (18).
`ContinuousEquivalent` maps its eigenvalues to the s-plane, s = ln(z) / h.
"""

from __future__ import annotations

import dataclasses

import numpy as np

EQUILIBRIUM_SETTLE = 2.0  # s of PD standing before the state is taken as the equilibrium


@dataclasses.dataclass
class LinearModel:
    """An LTI model with named states, inputs and outputs."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: list
    input_names: list
    output_names: list
    time_step: float  # s; 0 for continuous time
    x0: np.ndarray  # the operating point
    u0: np.ndarray
    equilibrium_residual: float  # max |x[n+1] - x[n]| at (x0, u0) (discrete), per step

    @property
    def discrete(self) -> bool:
        return self.time_step > 0.0


@dataclasses.dataclass
class Equilibrium:
    x: np.ndarray  # plant state [q; v]
    u: np.ndarray  # actuation (N m)
    anchors: np.ndarray  # 12: [a_x, a_y, slip] per foot


def StandingEquilibrium(scenario, settle: float = EQUILIBRIUM_SETTLE) -> Equilibrium:
    """The PD standing baseline's state, actuation and anchors after `settle` s on the
    scenario's terrain (sinkage = load / K_N there, v ~ 1e-9)."""
    from pydrake.systems.analysis import Simulator

    from locosoil.diagrams.stand import BuildStandingLoop

    diagram, _, _ = BuildStandingLoop(dataclasses.replace(scenario, duration=settle, target=None))
    sim = Simulator(diagram)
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
    from locosoil.diagrams.station import MakeStation

    return MakeStation(scenario, soil_mobility_refresh_steps=0, soil_fixed_anchors=equilibrium.anchors)


def LinearizeStation(scenario, equilibrium: Equilibrium | None = None) -> LinearModel:
    """The discrete linearization of the station about the standing equilibrium."""
    from pydrake.systems.primitives import Linearize

    eq = equilibrium or StandingEquilibrium(scenario)
    station, info = MakeAnalysisStation(scenario, eq)
    plant = station.GetSubsystemByName("plant")
    context = station.CreateDefaultContext()
    plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(context), eq.x)
    station.GetInputPort("actuation").FixValue(context, eq.u)
    lin = Linearize(station, context, input_port_index=station.GetInputPort("actuation").get_index(),
                    output_port_index=station.GetOutputPort("state").get_index(),
                    equilibrium_check_tolerance=np.inf)
    residual = float(np.max(np.abs(OneStep(station, context) - eq.x)))
    names = list(plant.GetStateNames(False))
    return LinearModel(lin.A(), lin.B(), lin.C(), lin.D(), names, list(plant.GetActuatorNames(False)), names,
                       lin.time_period(), eq.x.copy(), eq.u.copy(), residual)


def OneStep(station, context) -> np.ndarray:
    """The plant state after one discrete step of the station from `context` (not modified)."""
    plant = station.GetSubsystemByName("plant")
    update = station.EvalUniquePeriodicDiscreteUpdate(context)
    pc = plant.GetMyContextFromRoot(context)
    # The station's only discrete group is the plant's.
    assert update.num_groups() == 1 and pc.num_discrete_state_groups() == 1
    return np.array(update.get_vector(0).get_value())


def ContinuousEquivalent(z: np.ndarray, time_step: float) -> np.ndarray:
    """s = ln(z) / h of discrete eigenvalues z (complex); z = 0 maps to -inf."""
    z = np.asarray(z, complex)
    with np.errstate(divide="ignore"):
        return np.log(z) / time_step
