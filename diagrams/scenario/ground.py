"""The ground of a scenario: its shape (`height`: a slope, step edges, roughness and a height grid,
summed into one height map) and patches of different soils on it, typed like the rest of the
scenario and checked field by field (a bad map is one line naming the field, exit 2):

    ground:
      height:                # any of these, summed; none: flat at z = 0
        slope: {grade_deg: 10.0, direction_deg: 0.0, start: [1.0, 0.0]}   # a plane rising from a line
        steps: [{x: 2.0, rise: 0.05}, {x: 3.0, rise: -0.05}]               # edges across x, in m
        rough: {amplitude: 0.02, wavelength: 0.3, seed: 1}                 # band-limited, m
        grid: {file: heights.npy, resolution: 0.02, origin: [-1.0, -2.0]}  # a height map, m
      patches:               # rectangles, later ones on top; elsewhere the scenario's terrain
        - {soil: loose_clay, x: [2.0, 4.0], y: [-5.0, 5.0]}               # a Table I or Bekker name,
                                                                          # or a terrain file
The map covers `extent_x` x `extent_y` (m) at `resolution` (m between nodes); beyond it the
ground is level at its edge (models/ground/height_map.py says how each component is sampled). A
patch's soil is resolved as a scenario's terrain is (`soil`: a catalogue name or a terrain file,
`overrides`: SoilOverrides), of either family (spring-damper or Bekker: a scene of both has one
soil system per family, diagrams/builders/station.py).
"""

import dataclasses
import math
import types
from pathlib import Path
from typing import List, Optional

import numpy as np

from locosoil.diagrams.scenario.soils import ResolveSoil, SoilOverrides
from locosoil.models.errors import ParameterError
from locosoil.models.ground.height_map import BuildHeightMap, HeightMap
from locosoil.models.ground.soil_patches import SoilPatch, SoilPatches

MAX_NODES = 4_000_000  # the map's nodes (32 MB of heights)


@dataclasses.dataclass
class Slope:
    grade_deg: float = 0.0  # deg, in [0, 45)
    direction_deg: float = 0.0  # deg, the uphill direction from +x, counter-clockwise
    start: List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0])  # m, a point of the foot line
    length: Optional[float] = None  # m along the direction; None: up to the map's edge


@dataclasses.dataclass
class Step:
    x: Optional[float] = None  # m, the edge's x (required)
    rise: float = 0.0  # m, the height change at x (negative: down)


@dataclasses.dataclass
class Rough:
    amplitude: float = 0.0  # m, the largest |z| over the map
    wavelength: float = 0.3  # m, the band's centre
    seed: int = 0


@dataclasses.dataclass
class HeightGrid:
    file: str = ""  # a .npy of heights (m), rows along y, columns along x
    resolution: float = 0.02  # m between its nodes
    origin: List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0])  # m, its node (0, 0)


@dataclasses.dataclass
class GroundHeight:
    slope: Optional[Slope] = None
    steps: List[Step] = dataclasses.field(default_factory=list)
    rough: Optional[Rough] = None
    grid: Optional[HeightGrid] = None


@dataclasses.dataclass
class Patch:
    soil: str = ""  # a Table I or Bekker catalogue name, or a terrain file (required)
    x: List[float] = dataclasses.field(default_factory=list)  # m, [x_min, x_max]
    y: List[float] = dataclasses.field(default_factory=list)  # m, [y_min, y_max]
    overrides: SoilOverrides = dataclasses.field(default_factory=SoilOverrides)  # as a scenario's `soil`


@dataclasses.dataclass
class Ground:
    height: GroundHeight = dataclasses.field(default_factory=GroundHeight)
    patches: List[Patch] = dataclasses.field(default_factory=list)
    extent_x: List[float] = dataclasses.field(default_factory=lambda: [-2.0, 12.0])  # m, the map's x range
    extent_y: List[float] = dataclasses.field(default_factory=lambda: [-4.0, 4.0])  # m, its y range
    resolution: float = 0.02  # m between the map's nodes


def _bad(field, value, allowed):
    raise ParameterError(f"ground.{field} = {value!r} is out of range: allowed {allowed}")


def _finite(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _range(field, v):
    if not (isinstance(v, list) and len(v) == 2 and all(_finite(a) for a in v) and v[0] < v[1]):
        _bad(field, v, "[min, max] with min < max (m)")


def _pair(field, v):
    if not (isinstance(v, list) and len(v) == 2 and all(_finite(a) for a in v)):
        _bad(field, v, "2 finite numbers (m)")


def ResolveGround(ground: Ground, base_dir: str = "."):
    """(HeightMap or None, SoilPatches, the patches' soils) of a scenario's ground, checked; a
    grid file's relative path is taken from `base_dir`.

    Raises:
        ParameterError: one line naming the field and its allowed range.
    """
    _range("extent_x", ground.extent_x)
    _range("extent_y", ground.extent_y)
    if not (_finite(ground.resolution) and 0.001 <= ground.resolution <= 1.0):
        _bad("resolution", ground.resolution, "[0.001, 1] m")
    nodes = ((ground.extent_x[1] - ground.extent_x[0]) / ground.resolution + 1) * (
        (ground.extent_y[1] - ground.extent_y[0]) / ground.resolution + 1)
    if nodes > MAX_NODES:
        _bad("resolution", ground.resolution, f"a grid of at most {MAX_NODES} nodes over the extent "
             f"(this one has {nodes:.3g}): a coarser resolution or a smaller extent")
    h = ground.height
    slope = None
    if h.slope is not None:
        s = h.slope
        if not (_finite(s.grade_deg) and 0.0 <= s.grade_deg < 45.0):
            _bad("height.slope.grade_deg", s.grade_deg, "[0, 45) deg")
        if not _finite(s.direction_deg):
            _bad("height.slope.direction_deg", s.direction_deg, "a finite angle (deg)")
        _pair("height.slope.start", s.start)
        if s.length is not None and not (_finite(s.length) and s.length > 0.0):
            _bad("height.slope.length", s.length, "a finite length > 0 (m), or none")
        slope = (s.grade_deg, s.direction_deg, s.start, s.length)
    steps = []
    for k, st in enumerate(h.steps):
        if st.x is None:
            raise ParameterError(f"ground.height.steps[{k}].x is missing: allowed the edge's x (m)")
        if not _finite(st.x):
            _bad(f"height.steps[{k}].x", st.x, "a finite x (m)")
        if not (_finite(st.rise) and abs(st.rise) <= 0.5):
            _bad(f"height.steps[{k}].rise", st.rise, "[-0.5, 0.5] m")
        steps.append((st.x, st.rise))
    rough = None
    if h.rough is not None:
        r = h.rough
        if not (_finite(r.amplitude) and 0.0 <= r.amplitude <= 0.2):
            _bad("height.rough.amplitude", r.amplitude, "[0, 0.2] m")
        if not (_finite(r.wavelength) and 2.0 * ground.resolution <= r.wavelength <= 10.0):
            _bad("height.rough.wavelength", r.wavelength, f"[{2 * ground.resolution:g}, 10] m (two nodes at least)")
        if not (isinstance(r.seed, int) and not isinstance(r.seed, bool) and r.seed >= 0):
            _bad("height.rough.seed", r.seed, "an integer >= 0")
        rough = (r.amplitude, r.wavelength, r.seed)
    grid = _LoadGrid(h.grid, base_dir) if h.grid is not None else None
    patches, soils = [], []
    for k, p in enumerate(ground.patches):
        where = f"ground.patches[{k}]"
        if not p.soil:
            raise ParameterError(f"{where}.soil is missing: allowed a Table I or Bekker name, or a terrain file")
        for axis, v in (("x", p.x), ("y", p.y)):
            if not (isinstance(v, list) and len(v) == 2 and all(_finite(a) for a in v) and v[0] < v[1]):
                raise ParameterError(f"{where}.{axis} = {v!r} is out of range: allowed [min, max] with min < max (m)")
        try:
            soil = ResolveSoil(types.SimpleNamespace(terrain=p.soil, soil=p.overrides))
        except ParameterError as e:  # ResolveSoil names the scenario's field: here it is the patch's soil
            raise ParameterError(f"{where}: {str(e).replace('terrain = ', 'soil = ', 1)}") from None
        patches.append(SoilPatch(soil.name, tuple(p.x), tuple(p.y)))
        soils.append(soil)
    shaped = slope is not None or steps or rough is not None or grid is not None
    height_map = BuildHeightMap(ground.extent_x, ground.extent_y, ground.resolution, slope, steps, rough,
                                grid) if shaped else None
    return height_map, SoilPatches(tuple(patches)), soils


def _LoadGrid(g: HeightGrid, base_dir: str) -> HeightMap:
    if not g.file:
        raise ParameterError("ground.height.grid.file is missing: allowed a .npy file of heights (m)")
    path = Path(g.file) if Path(g.file).is_absolute() else Path(base_dir) / g.file
    if not path.is_file():
        raise ParameterError(f"ground.height.grid.file = {g.file!r} does not exist")
    try:
        z = np.load(path, allow_pickle=False)
    except (ValueError, OSError) as e:
        raise ParameterError(f"ground.height.grid.file = {g.file!r} is not a .npy array: {str(e).splitlines()[0]}") from None
    if z.ndim != 2 or min(z.shape) < 2 or not np.issubdtype(z.dtype, np.number) or not np.all(np.isfinite(z)):
        raise ParameterError(f"ground.height.grid.file = {g.file!r} has shape {z.shape} ({z.dtype}): allowed a 2-D "
                             "array of finite heights (m), at least 2 x 2, rows along y")
    if not (_finite(g.resolution) and g.resolution > 0.0):
        _bad("height.grid.resolution", g.resolution, "a finite value > 0 (m)")
    _pair("height.grid.origin", g.origin)
    return HeightMap(np.asarray(z, float), (float(g.origin[0]), float(g.origin[1])), float(g.resolution))


def LoadGroundFile(path: str) -> Ground:
    """A ground file (`--ground FILE.yaml`): the Ground fields at its top level, or under a `ground`
    key; a grid file's relative path is taken from the file's folder. One line naming the file and
    the field on a bad one."""
    import yaml
    from pydrake.common.yaml import yaml_load_typed

    from locosoil.models.yaml_files import check_yaml_fields, read_yaml_file

    raw = read_yaml_file(path, "ground file")
    if isinstance(raw, dict) and set(raw) == {"ground"}:
        raw = raw["ground"]
    if not isinstance(raw, dict):
        raise ParameterError(f"ground file {path}: allowed a YAML mapping of "
                             f"{', '.join(f.name for f in dataclasses.fields(Ground))}")
    check_yaml_fields(raw, Ground, label=f"ground file {path}: ", kind="ground")
    try:
        ground = yaml_load_typed(schema=Ground, data=yaml.safe_dump(raw))
    except (RuntimeError, ValueError, TypeError, yaml.YAMLError) as e:
        raise ParameterError(f"ground file {path}: {str(e).splitlines()[0]}") from None
    grid = ground.height.grid
    if grid is not None and grid.file and not Path(grid.file).is_absolute():
        grid.file = str(Path(path).resolve().parent / grid.file)
    return ground
