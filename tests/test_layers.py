"""The package's structure: imports run one way, models <- systems <- analysis <- diagrams (a
module imports only from its own layer or the ones before it, function-level imports included),
and no module is over 400 lines."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("models", "systems", "analysis", "diagrams")  # each may import only from those before it
MAX_LINES = 400


def _modules():
    for layer in LAYERS:
        for path in sorted((ROOT / layer).rglob("*.py")):
            yield layer, path


def _imported_layers(path: Path):
    """(line, imported locosoil layer) of every import in the module, wherever it stands."""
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
                yield node.lineno, parts[0], f"bare import {name!r} (use locosoil.{name})"
            elif parts[0] == "locosoil" and len(parts) > 1 and parts[1] in LAYERS:
                yield node.lineno, parts[1], None


def test_imports_run_one_way():
    back_edges = []
    for layer, path in _modules():
        rank = LAYERS.index(layer)
        for line, target, bare in _imported_layers(path):
            rel = path.relative_to(ROOT)
            if bare:
                back_edges.append(f"{rel}:{line}: {bare}")
            elif LAYERS.index(target) > rank:
                back_edges.append(f"{rel}:{line}: {layer} imports {target}")
    assert not back_edges, "imports against the layering:\n" + "\n".join(back_edges)


def test_the_layer_check_sees_a_back_edge(tmp_path):
    """The checker itself: a function-level import of diagrams from analysis is found."""
    f = tmp_path / "bad.py"
    f.write_text("def f():\n    from locosoil.diagrams.station import MakeStation\n    return MakeStation\n")
    assert [(line, target) for line, target, _ in _imported_layers(f)] == [(2, "diagrams"), (2, "diagrams")]


@pytest.mark.parametrize("layer", LAYERS)
def test_no_module_is_over_400_lines(layer):
    long = [f"{p.relative_to(ROOT)}: {n}" for lay, p in _modules() if lay == layer
            for n in [len(p.read_text().splitlines())] if n > MAX_LINES]
    assert not long, f"modules over {MAX_LINES} lines: {long}"


def test_the_soil_law_is_one_pure_module_shared_by_plant_and_controller():
    law = (ROOT / "systems" / "soil_law.py").read_text()
    assert "LeafSystem" not in law and "pydrake.systems" not in law
    for user in ("soil_contact_force.py", "leg_force_mpc.py"):
        assert "from locosoil.systems.soil_law import" in (ROOT / "systems" / user).read_text()
    assert "soil_contact_force" not in (ROOT / "systems" / "leg_force_mpc.py").read_text()
