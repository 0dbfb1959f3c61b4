"""Linearization of a built station (plant + soil, no controller): pure functions of a system
and a Context (the station is handed in; `locosoil.diagrams.builders.linearization` builds it and finds
the standing equilibrium).

`LinearizeSystem(station, context)` calls Drake's `Linearize`, which converts the station to
AutoDiffXd (SoilContactForce is a TemplateSystem) and differentiates one discrete step:
    x[n+1] = A x[n] + B u[n],   y = C x + D u,   x = [q; v] (49), u = actuation (18).
`ContinuousEquivalent` maps its eigenvalues to the s-plane, s = ln(z) / h.
"""

from __future__ import annotations

import dataclasses

import numpy as np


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


def LinearizeSystem(station, context, input_port: str = "actuation", output_port: str = "state",
                    x0=None, u0=None) -> LinearModel:
    """The discrete linearization of a built station (plant + soil Diagram; handed in, not
    built here) about the state and input fixed in `context`, with Drake's `Linearize`, and
    the residual of that point after one step (0 at an equilibrium)."""
    from pydrake.systems.primitives import Linearize

    plant = station.GetSubsystemByName("plant")
    lin = Linearize(station, context, input_port_index=station.GetInputPort(input_port).get_index(),
                    output_port_index=station.GetOutputPort(output_port).get_index(),
                    equilibrium_check_tolerance=np.inf)
    x = plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(context)).copy() if x0 is None else x0
    u = station.GetInputPort(input_port).Eval(context).copy() if u0 is None else u0
    residual = float(np.max(np.abs(OneStep(station, context) - x)))
    names = list(plant.GetStateNames(False))
    return LinearModel(lin.A(), lin.B(), lin.C(), lin.D(), names, list(plant.GetActuatorNames(False)), names,
                       lin.time_period(), np.array(x), np.array(u), residual)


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
