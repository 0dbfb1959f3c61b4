"""TrunkPush: an impulsive push on the trunk as an externally applied spatial force.

The impulse J (N s) along a unit direction u (world) is spread evenly over [t0, t0 + T): the
force F = J / T u acts at the trunk's centre of mass, zero outside that window. On a discrete
plant of step h the applied impulse is exactly J when T is a multiple of h and t0 one of the
steps (the force is sampled at the start of each step).

Ports: output `spatial_forces` (a list with one ExternallyAppliedSpatialForce), to be combined
with the soil's by an ExternallyAppliedSpatialForceMultiplexer.
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import LeafSystem

from locosoil.models.robots.robot import floating_body


class TrunkPush(LeafSystem):
    """Args: plant (finalized), impulse (N s), direction (3, world), start time t0 (s),
    duration T (s)."""

    def __init__(self, plant, impulse: float, direction, start: float, duration: float):
        super().__init__()
        u = np.asarray(direction, float)
        self._F_W = impulse / duration * u / np.linalg.norm(u)  # N
        self._window = (float(start), float(start) + float(duration))
        trunk = floating_body(plant)
        self._force = ExternallyAppliedSpatialForce()
        self._force.body_index = trunk.index()
        self._force.p_BoBq_B = trunk.default_com()
        self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]), self._Calc,
            {self.time_ticket()})

    def force_at(self, t: float) -> np.ndarray:
        """f (N, world) applied at time t."""
        t0, t1 = self._window
        return self._F_W if t0 - 1e-12 <= t < t1 - 1e-12 else np.zeros(3)

    def _Calc(self, context, output):
        self._force.F_Bq_W = SpatialForce(np.zeros(3), self.force_at(context.get_time()))
        output.set_value([self._force])
