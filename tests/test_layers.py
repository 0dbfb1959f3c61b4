"""The package's structure: imports run one way, models <- systems <- analysis <- diagrams (a
module imports only from its own layer or the ones before it, function-level imports included);
inside a layer, a room (sub-package) imports only itself and the rooms below it; no room holds
more than 12 modules, no module is over 400 lines, and each room says what it holds."""

import ast
import importlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("models", "systems", "analysis", "diagrams")  # each may import only from those before it
# Per layer, each room's rank: a room imports only rooms of a lower rank (and itself). A module at
# the layer's root (models/errors.py) is below every room and imports none of them; the layer's
# own `__init__.py`, its public face (`from locosoil.systems import foot_force`), is above them all.
ROOMS = {
    "models": {"robots": 0, "soils": 0, "ground": 0},
    "systems": {"multibody": 0, "scene": 1, "soil": 1, "sensing": 1, "estimation": 2, "control": 2,
                "locomotion": 3},
    "analysis": {"outcome": 0, "dynamics": 0, "reports": 1, "figures": 1},
    "diagrams": {"scenario": 0, "builders": 1, "experiments": 2, "bench": 3, "cli": 4},
}
ROOT_RANK, FACADE_RANK = -1, 99
MAX_LINES = 400
MAX_MODULES = 12


def _modules():
    for layer in LAYERS:
        for path in sorted((ROOT / layer).rglob("*.py")):
            yield layer, path


def _room(layer: str, path: Path, root: Path = ROOT):
    parts = path.relative_to(root / layer).parts
    return parts[0] if len(parts) > 1 else None


def _imports(path: Path):
    """(line, imported locosoil layer, its room or None, bare-import message or None) of every
    import in the module, wherever it stands."""
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        for name in names:
            parts = name.split(".")
            if parts[0] in LAYERS:
                yield node.lineno, parts[0], None, f"bare import {name!r} (use locosoil.{name})"
            elif parts[0] == "locosoil" and len(parts) > 1 and parts[1] in LAYERS:
                room = parts[2] if len(parts) > 2 and parts[2] in ROOMS[parts[1]] else None
                yield node.lineno, parts[1], room, None


def _back_edges(layer: str, path: Path, rel: str, root: Path = ROOT):
    """The imports of `path` (in `layer`) against the layering, one message per line and edge."""
    return sorted(set(_edges(layer, path, rel, root)))


def _edges(layer, path, rel, root):
    rank = LAYERS.index(layer)
    room = _room(layer, path, root)
    own = ROOMS[layer].get(room, ROOT_RANK) if room else FACADE_RANK if path.name == "__init__.py" else ROOT_RANK
    for line, target, target_room, bare in _imports(path):
        if bare:
            yield f"{rel}:{line}: {bare}"
        elif LAYERS.index(target) > rank:
            yield f"{rel}:{line}: {layer} imports {target}"
        elif target == layer and target_room is not None and target_room != room \
                and ROOMS[layer][target_room] >= own:
            yield f"{rel}:{line}: {layer}.{room or '(root)'} imports {layer}.{target_room}"


def test_imports_run_one_way():
    back_edges = [e for layer, path in _modules() for e in _back_edges(layer, path, str(path.relative_to(ROOT)))]
    assert not back_edges, "imports against the layering:\n" + "\n".join(back_edges)


def test_the_layer_check_sees_a_back_edge(tmp_path):
    """The checker itself: a function-level import of diagrams from analysis is found."""
    f = tmp_path / "bad.py"
    f.write_text("def f():\n    from locosoil.diagrams.builders.station import MakeStation\n    return MakeStation\n")
    assert [(line, target, room) for line, target, room, _ in _imports(f)] == [(2, "diagrams", "builders")] * 2


def test_the_room_check_sees_a_back_edge(tmp_path):
    """Inside a layer: the soil importing the controllers (a room above it) is a back edge, the
    controllers importing the soil is not, and the CLI may import every room."""
    layer_dir = tmp_path / "systems" / "soil"
    layer_dir.mkdir(parents=True)
    bad = layer_dir / "bad.py"
    bad.write_text("from locosoil.systems.control.linear_mpc import LinearMpc\n")
    assert _back_edges("systems", bad, "bad.py", tmp_path) == ["bad.py:1: systems.soil imports systems.control"]
    good = tmp_path / "systems" / "control" / "good.py"
    good.parent.mkdir()
    good.write_text("from locosoil.systems.soil.soil_law import SoilLaw\n")
    assert _back_edges("systems", good, "good.py", tmp_path) == []
    cli = tmp_path / "diagrams" / "cli" / "x.py"
    cli.parent.mkdir(parents=True)
    cli.write_text("from locosoil.diagrams.bench.bench import RunBench\n"
                   "from locosoil.diagrams.scenario.schema import Scenario\n")
    assert _back_edges("diagrams", cli, "x.py", tmp_path) == []
    # At the layer's root: a plain module is below every room, the facade `__init__` above them.
    for name, expected in (("errors.py", ["r.py:1: systems.(root) imports systems.soil"]), ("__init__.py", [])):
        root_module = tmp_path / "systems" / name
        root_module.write_text("from locosoil.systems.soil.soil_law import SoilLaw\n")
        assert _back_edges("systems", root_module, "r.py", tmp_path) == expected


def test_every_room_is_declared_and_says_what_it_holds():
    for layer in LAYERS:
        found = {p.parent.name for p in (ROOT / layer).glob("*/__init__.py")}
        assert found == set(ROOMS[layer]), f"{layer}: rooms on disk {sorted(found)} vs declared {sorted(ROOMS[layer])}"
        for room in found:
            doc = ast.get_docstring(ast.parse((ROOT / layer / room / "__init__.py").read_text()))
            assert doc and len(doc.split()) >= 15, f"{layer}/{room}/__init__.py says too little: {doc!r}"


@pytest.mark.parametrize("layer", LAYERS)
def test_no_folder_holds_more_than_12_modules(layer):
    folders = {}
    for lay, p in _modules():
        if lay == layer and p.name not in ("__init__.py", "__main__.py"):
            folders.setdefault(p.parent.relative_to(ROOT), []).append(p.name)
    crowded = {str(d): len(m) for d, m in folders.items() if len(m) > MAX_MODULES}
    assert not crowded, f"folders over {MAX_MODULES} modules: {crowded}"


@pytest.mark.parametrize("layer", LAYERS)
def test_no_module_is_over_400_lines(layer):
    long = [f"{p.relative_to(ROOT)}: {n}" for lay, p in _modules() if lay == layer
            for n in [len(p.read_text().splitlines())] if n > MAX_LINES]
    assert not long, f"modules over {MAX_LINES} lines: {long}"


@pytest.mark.parametrize("layer", ("systems", "analysis", "diagrams"))
def test_every_public_name_resolves_from_its_layer(layer):
    """`from locosoil.diagrams import MakeClosedLoop` (the README's one import per name) works for
    every name a layer exports, and each is the object its own module defines."""
    package = importlib.import_module(f"locosoil.{layer}")
    assert package.__all__
    for name in package.__all__:
        obj = getattr(package, name)
        home = importlib.import_module(obj.__module__)
        assert home.__name__.startswith(f"locosoil.{layer}.") and getattr(home, name) is obj, name
    with pytest.raises(AttributeError):
        getattr(package, "NoSuchName")


def test_the_soil_law_is_one_pure_module_shared_by_plant_and_controller():
    law = (ROOT / "systems" / "soil" / "soil_law.py").read_text()
    assert "LeafSystem" not in law and "pydrake.systems" not in law
    for user in ("soil/soil_contact_force.py", "control/leg_force_mpc.py"):
        assert "from locosoil.systems.soil.soil_law import" in (ROOT / "systems" / user).read_text()
    assert "soil_contact_force" not in (ROOT / "systems" / "control" / "leg_force_mpc.py").read_text()
