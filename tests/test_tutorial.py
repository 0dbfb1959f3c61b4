"""The tutorial notebook runs from top to bottom (nbclient, the test extra), and what it prints
is what it says: both targets reached, a linearization of the station's size."""

import os
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

NOTEBOOK = Path(__file__).resolve().parents[1] / "notebooks" / "tutorial.ipynb"


def test_the_tutorial_notebook_executes(tmp_path):
    try:
        import nbformat
        from nbclient import NotebookClient
    except ImportError:
        if os.environ.get("LOCOSOIL_REQUIRE_TOOLS"):
            pytest.fail("nbclient is not installed (the test extra)")
        pytest.skip("nbclient is not installed")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    text = "\n".join(out.get("text", "") for cell in nb.cells if cell.cell_type == "code"
                     for out in cell.get("outputs", []) if out.get("output_type") == "stream")
    assert "inputs:  ['target', 'applied_spatial_force']" in text
    errors = [line for line in text.splitlines() if line.startswith("target ")]
    assert len(errors) == 2
    for line in errors:  # per-axis errors in mm, well under the paper's best 5 mm
        values = [float(v) for v in line.split("[")[1].split("]")[0].split()]
        assert max(values) < 1e-2, line
    assert "(49, 49) (49, 18)" in text
    figures = sum(1 for cell in nb.cells for out in cell.get("outputs", []) if "image/png" in out.get("data", {}))
    assert figures == 2
