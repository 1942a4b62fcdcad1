"""Every tutorial notebook of docs/notebooks/ runs without error on a real Jupyter kernel."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOKS = sorted((Path(__file__).resolve().parents[2] / "docs" / "notebooks").glob("*.ipynb"))
pytestmark = pytest.mark.slow


def test_the_tutorials_are_there():
    names = {p.stem for p in NOTEBOOKS}
    assert {"dynamics", "cartesian_inertia", "constrained_dynamics", "tracking",
            "visual_servoing", "obstacle_avoidance", "redundancy", "regulation",
            "collision_detection", "identification", "urdf_tracking"} <= names


def test_committed_notebooks_carry_no_outputs():
    for path in NOTEBOOKS:
        notebook = nbformat.read(path, as_version=4)
        for cell in notebook.cells:
            if cell.cell_type == "code":
                assert not cell.outputs and cell.execution_count is None, path.name


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes(path, tmp_path, monkeypatch):
    # the kernel is this interpreter (ipykernel installed beside armkit)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(sys.path))
    notebook = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(notebook, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    shown = [output for cell in notebook.cells if cell.cell_type == "code"
             for output in cell.outputs]
    assert not [o for o in shown if o.output_type == "error"]
    html = [o["data"]["text/html"] for o in shown
            if o.output_type in ("execute_result", "display_data") and "text/html" in o["data"]]
    assert html, f"{path.name} displayed no rich output"
