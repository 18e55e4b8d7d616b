"""The notebooks run from a clean kernel and are stored without outputs (STYLE habit 11)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from gaitlib.alip.library_path import LibraryNotFoundError, find_library

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

REPO = Path(__file__).resolve().parents[2]
NOTEBOOKS = sorted((REPO / "notebooks").glob("*.ipynb"))
CELL_TIMEOUT_S = 300


def execute(notebook, monkeypatch) -> None:
    """Run every cell in a fresh python3 kernel started at the repository root, Agg backend."""
    monkeypatch.setenv("MPLBACKEND", "Agg")
    path = os.pathsep.join(p for p in (str(REPO), os.environ.get("PYTHONPATH", "")) if p)
    monkeypatch.setenv("PYTHONPATH", path)
    client = nbclient.NotebookClient(
        notebook,
        timeout=CELL_TIMEOUT_S,
        kernel_name="python3",
        resources={"metadata": {"path": str(REPO)}},
    )
    client.execute()


def test_there_are_numbered_notebooks():
    """The notebooks folder holds notebooks named NN_topic.ipynb."""
    assert NOTEBOOKS, "no notebooks found in notebooks/"
    for path in NOTEBOOKS:
        assert path.name[:2].isdigit() and path.name[2] == "_", path.name


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_is_stored_without_outputs(path):
    """Code cells carry no outputs and no execution counts (outputs are cleared before commit)."""
    notebook = nbformat.read(path, as_version=4)
    dirty = [
        index
        for index, cell in enumerate(notebook.cells)
        if cell.cell_type == "code" and (cell.outputs or cell.execution_count is not None)
    ]
    assert not dirty, f"{path.name}: cells {dirty} have outputs; clear them before committing"


def test_a_failing_cell_fails_the_run(monkeypatch):
    """The runner used below reports an exception in any cell as an error (no silent pass)."""
    notebook = nbformat.v4.new_notebook(
        cells=[nbformat.v4.new_code_cell("x = 1"), nbformat.v4.new_code_cell("1 / 0")]
    )
    with pytest.raises(nbclient.exceptions.CellExecutionError, match="ZeroDivisionError"):
        execute(notebook, monkeypatch)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes_without_errors(path, monkeypatch):
    """Every cell of the notebook runs without raising, on the repository's gait library."""
    try:
        find_library(root=REPO)
    except LibraryNotFoundError as err:
        pytest.skip(f"the notebooks read a gait library: {err}")
    notebook = nbformat.read(path, as_version=4)
    try:
        execute(notebook, monkeypatch)
    except nbclient.exceptions.CellExecutionError as err:
        pytest.fail(f"{path.name} failed:\n{err}")
