"""The ground's shape as a height map: a regular grid of heights z(x, y) (m, world), read between
its nodes by bilinear interpolation, with the surface normal of that interpolant. Outside the grid
the ground continues level at its edge's height (the lookup clamps (x, y) to the grid).

`BuildHeightMap` sums the components a scenario's `ground.height` names, each sampled at the nodes:
- a slope: a plane rising at `grade_deg` along the horizontal direction `direction_deg` (from +x,
  counter-clockwise) from the line through `start` across it, for `length` m along it (None: on to
  the grid's edge), level before the line and after its top;
- step edges across x: at x >= `x` the height changes by `rise` (m);
- roughness: band-limited, a sum of ROUGH_WAVES cosines whose wavelengths lie within a factor
  ROUGH_BAND of `wavelength`, in seeded random directions and phases, scaled so that the largest
  |z| over the grid's nodes is `amplitude`;
- a user's grid (a .npy of heights, rows along y, columns along x, at `resolution` from `origin`),
  read by the same bilinear interpolation (level at its edges beyond it).
A step is an edge between two nodes: the interpolant ramps across one cell (the resolution), so a
finer resolution makes it steeper.

Layout for the compiled kernels (`HeightMap.kernel_arrays`): `grid` (ny x nx, heights, row j at
y = y0 + j res, column i at x = x0 + i res) and `meta` [1 (a map), x0, y0, res, nx, ny].
"""

import dataclasses
import math

import numpy as np

ROUGH_WAVES = 24  # cosines in the band-limited roughness
ROUGH_BAND = 2.0  # their wavelengths lie within [wavelength / band, wavelength * band]^(1/2)


@dataclasses.dataclass(frozen=True)
class HeightMap:
    """Heights z (m) at the nodes of a regular grid: z[j, i] at (x0 + i res, y0 + j res)."""

    z: np.ndarray  # ny x nx, m
    origin: tuple  # (x0, y0), m: the node (0, 0)
    resolution: float  # m between nodes

    @property
    def shape(self) -> tuple:
        return self.z.shape

    def kernel_arrays(self):
        """(grid, meta) as the compiled kernels read them (see the module docstring)."""
        ny, nx = self.z.shape
        meta = np.array([1.0, self.origin[0], self.origin[1], self.resolution, float(nx), float(ny)])
        return np.ascontiguousarray(self.z, float), meta

    def height(self, x, y):
        """z (m) of the interpolant at (x, y) (scalars, a float; or arrays)."""
        if isinstance(x, (float, int)) and isinstance(y, (float, int)):
            return self._scalar(float(x), float(y))[0]
        return self._bilinear(x, y)[0]

    def _scalar(self, x: float, y: float) -> tuple:
        """(z, dz/dx, dz/dy) of the interpolant at one point in plain floats (~20x cheaper than the
        arrays' path: the walking controllers ask a few thousand times a simulated second)."""
        ny, nx = self.z.shape
        u, v = (x - self.origin[0]) / self.resolution, (y - self.origin[1]) / self.resolution
        gu, gv = 0.0 <= u <= nx - 1, 0.0 <= v <= ny - 1
        u, v = min(max(u, 0.0), nx - 1.0), min(max(v, 0.0), ny - 1.0)
        i, j = min(int(u), max(nx - 2, 0)), min(int(v), max(ny - 2, 0))
        i1, j1 = min(i + 1, nx - 1), min(j + 1, ny - 1)
        fu, fv = u - i, v - j
        z = self.z
        z00, z10, z01, z11 = z[j, i].item(), z[j, i1].item(), z[j1, i].item(), z[j1, i1].item()
        h = (1.0 - fu) * (1.0 - fv) * z00 + fu * (1.0 - fv) * z10 + (1.0 - fu) * fv * z01 + fu * fv * z11
        gx = ((1.0 - fv) * (z10 - z00) + fv * (z11 - z01)) / self.resolution if gu else 0.0
        gy = ((1.0 - fu) * (z01 - z00) + fu * (z11 - z10)) / self.resolution if gv else 0.0
        return h, gx, gy

    def gradient(self, x, y):
        """(dz/dx, dz/dy) of the interpolant at (x, y); 0 outside the grid."""
        if isinstance(x, (float, int)) and isinstance(y, (float, int)):
            return self._scalar(float(x), float(y))[1:]
        return self._bilinear(x, y)[1:]

    def steepest(self) -> float:
        """The largest |grad z| between the grid's nodes (m/m)."""
        if min(self.z.shape) < 2:
            return 0.0
        gx = np.abs(np.diff(self.z, axis=1)).max() / self.resolution
        gy = np.abs(np.diff(self.z, axis=0)).max() / self.resolution
        return float(max(gx, gy))

    def normal(self, x, y) -> np.ndarray:
        """The unit surface normal (3, or 3 x N), pointing up."""
        gx, gy = self.gradient(x, y)
        n = np.array([-np.asarray(gx, float), -np.asarray(gy, float), np.ones_like(np.asarray(gx, float))])
        return n / np.linalg.norm(n, axis=0)

    def _bilinear(self, x, y):
        ny, nx = self.z.shape
        u = (np.asarray(x, float) - self.origin[0]) / self.resolution
        v = (np.asarray(y, float) - self.origin[1]) / self.resolution
        inside_u = (u >= 0.0) & (u <= nx - 1)
        inside_v = (v >= 0.0) & (v <= ny - 1)
        u, v = np.clip(u, 0.0, nx - 1), np.clip(v, 0.0, ny - 1)
        i = np.minimum(np.floor(u).astype(int), max(nx - 2, 0))
        j = np.minimum(np.floor(v).astype(int), max(ny - 2, 0))
        fu, fv = u - i, v - j
        i1, j1 = np.minimum(i + 1, nx - 1), np.minimum(j + 1, ny - 1)
        z00, z10, z01, z11 = self.z[j, i], self.z[j, i1], self.z[j1, i], self.z[j1, i1]
        z = (1 - fu) * (1 - fv) * z00 + fu * (1 - fv) * z10 + (1 - fu) * fv * z01 + fu * fv * z11
        gx = ((1 - fv) * (z10 - z00) + fv * (z11 - z01)) / self.resolution * inside_u
        gy = ((1 - fu) * (z01 - z00) + fu * (z11 - z10)) / self.resolution * inside_v
        return z, gx, gy


def FlatMap(extent_x=(-1.0, 1.0), extent_y=(-1.0, 1.0), resolution: float = 0.5) -> HeightMap:
    """A level map at z = 0 (what `BuildHeightMap` gives for no height components)."""
    return _Empty(extent_x, extent_y, resolution)


def _Empty(extent_x, extent_y, resolution) -> HeightMap:
    nx = int(math.ceil((extent_x[1] - extent_x[0]) / resolution - 1e-9)) + 1
    ny = int(math.ceil((extent_y[1] - extent_y[0]) / resolution - 1e-9)) + 1
    return HeightMap(np.zeros((ny, nx)), (float(extent_x[0]), float(extent_y[0])), float(resolution))


def SlopeHeights(X, Y, grade_deg: float, direction_deg: float, start, length=None) -> np.ndarray:
    """The slope's heights at nodes (X, Y) (m): tan(grade) times the distance along the direction
    past the line through `start`, clipped to [0, length]."""
    d = math.radians(direction_deg)
    s = (X - start[0]) * math.cos(d) + (Y - start[1]) * math.sin(d)
    s = np.clip(s, 0.0, math.inf if length is None else length)
    return math.tan(math.radians(grade_deg)) * s


def StepHeights(X, edges) -> np.ndarray:
    """Step edges across x: sum of `rise` where X >= `x`, for (x, rise) pairs (m)."""
    z = np.zeros_like(X)
    for x, rise in edges:
        z = z + np.where(X >= x - 1e-12, rise, 0.0)
    return z


def RoughHeights(X, Y, amplitude: float, wavelength: float, seed: int) -> np.ndarray:
    """Band-limited roughness at nodes (X, Y): ROUGH_WAVES seeded cosines (see the module
    docstring), scaled so that max |z| over the nodes is `amplitude` (m)."""
    rng = np.random.default_rng(seed)
    lam = wavelength * ROUGH_BAND ** rng.uniform(-0.5, 0.5, ROUGH_WAVES)
    theta = rng.uniform(0.0, 2.0 * math.pi, ROUGH_WAVES)
    phase = rng.uniform(0.0, 2.0 * math.pi, ROUGH_WAVES)
    z = np.zeros_like(X)
    for lk, tk, pk in zip(lam, theta, phase):
        k = 2.0 * math.pi / lk
        z = z + np.cos(k * (X * math.cos(tk) + Y * math.sin(tk)) + pk)
    peak = np.abs(z).max()
    return z * (amplitude / peak) if peak > 0.0 else z


def BuildHeightMap(extent_x, extent_y, resolution: float, slope=None, steps=(), rough=None,
                   grid: HeightMap = None) -> HeightMap:
    """The summed height map over [extent_x] x [extent_y] at `resolution` (m). `slope`: (grade_deg,
    direction_deg, start, length) or None; `steps`: (x, rise) pairs; `rough`: (amplitude,
    wavelength, seed) or None; `grid`: a user's HeightMap, sampled bilinearly."""
    base = _Empty(extent_x, extent_y, resolution)
    ny, nx = base.z.shape
    X, Y = np.meshgrid(base.origin[0] + resolution * np.arange(nx), base.origin[1] + resolution * np.arange(ny))
    z = np.zeros_like(X)
    if slope is not None:
        z = z + SlopeHeights(X, Y, *slope)
    if steps:
        z = z + StepHeights(X, steps)
    if rough is not None:
        z = z + RoughHeights(X, Y, *rough)
    if grid is not None:
        z = z + grid.height(X, Y)
    return HeightMap(z, base.origin, base.resolution)
