"""TerrainRangeSensor: the trunk's height above the ground under it, as a downward range sensor
(a depth camera's or a LiDAR's ground returns, compensated for the trunk's attitude) measures it
against the true ground, with white noise, every `period`.

The estimator (systems.sensing.trunk_state_estimator) compares it with its own trunk's height
above the map it sees, so the height stays tied to the ground when the feet sink together, which
the still-foot model cannot tell from standing: on the realistic transition course the trunk's
height read +4 to +78 mm high after the stop on dry sand, whose stance feet keep sinking at under
5 cm/s. The map's own error (`realism.map_noise`) is then the measurement's too.

Ports: input `state` (the plant's true [q; v]); output `trunk_height_above_ground` (2: the last
sample's height (m) and its time (s); NaN before the first sample). State (Context): the held
sample and the number of samples taken (which seeds each sample's noise).
"""

import dataclasses

import numpy as np
from pydrake.systems.framework import LeafSystem

from locosoil.systems.sensing.terrain_view import height


@dataclasses.dataclass
class RangeParams:
    noise: float = 0.005  # m, 1 sigma per sample (a depth camera's ground fit at ~0.7 m: 1 % of range)
    period: float = 0.02  # s, 50 Hz (a depth camera's frame rate is 30-90 Hz)


class TerrainRangeSensor(LeafSystem):
    """Args: nq, nv (the plant's), ground (the true HeightMap, or None: flat at z = 0), params,
    seed (the scenario's random_seed)."""

    def __init__(self, nq: int, nv: int, ground=None, params: RangeParams = None, seed: int = 0):
        super().__init__()
        self._p = params or RangeParams()
        self._ground, self._seed = ground, int(seed)
        self._state = self.DeclareVectorInputPort("state", nq + nv)
        self._y = self.DeclareDiscreteState(np.full(2, np.nan))
        self._k = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(self._p.period, 0.0, self._Sample)
        self.DeclareStateOutputPort("trunk_height_above_ground", self._y)

    def _Sample(self, context, discrete_state):
        x = self._state.Eval(context)
        k = int(context.get_discrete_state(self._k).value()[0])
        noise = self._p.noise * np.random.default_rng([self._seed, 0x7A6, k]).standard_normal()
        z = float(x[6]) - height(self._ground, float(x[4]), float(x[5])) + noise
        discrete_state.get_mutable_vector(self._y).SetFromVector([z, context.get_time()])
        discrete_state.get_mutable_vector(self._k).SetFromVector([k + 1])
