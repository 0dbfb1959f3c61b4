"""Patches of different soils on the ground: axis-aligned rectangles in the horizontal plane, each
naming its soil (resolved by the scenario: a catalogue name or a terrain file, with overrides).
Later patches lie on top of earlier ones; outside every patch the scenario's own terrain.

Layout for the compiled kernels (`SoilPatches.kernel_rects`): P x 4 [x_min, x_max, y_min, y_max]
(m); a point's soil index is 1 + the last patch that holds it (edges included), 0 outside all.
"""

import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class SoilPatch:
    soil: str  # the soil's name (for reports; the law comes from the scenario's resolution)
    x: tuple  # (x_min, x_max), m
    y: tuple  # (y_min, y_max), m


@dataclasses.dataclass(frozen=True)
class SoilPatches:
    patches: tuple = ()  # SoilPatch, bottom to top

    def kernel_rects(self) -> np.ndarray:
        """P x 4 [x_min, x_max, y_min, y_max] (at least one row: a patch nowhere when there are none)."""
        if not self.patches:
            return np.array([[1.0, -1.0, 1.0, -1.0]])  # empty: holds no point
        return np.array([[p.x[0], p.x[1], p.y[0], p.y[1]] for p in self.patches], float)

    def index(self, x, y) -> np.ndarray:
        """The soil index (0: the scenario's terrain; k: patch k - 1) at (x, y), arrays or scalars."""
        x, y = np.asarray(x, float), np.asarray(y, float)
        out = np.zeros(np.broadcast(x, y).shape, int)
        for k, p in enumerate(self.patches):
            inside = (x >= p.x[0]) & (x <= p.x[1]) & (y >= p.y[0]) & (y <= p.y[1])
            out = np.where(inside, k + 1, out)
        return out
