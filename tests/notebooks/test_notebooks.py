"""The notebooks run from a clean kernel and are stored without outputs (STYLE habit 11).

They are executed as a user of the installed package runs them: the kernel starts in an empty
folder outside the checkout, so a notebook that finds its data by the checkout's layout (a
relative ``library/…`` path, ``parents[2]``) fails here; the shipped libraries come through
:mod:`gaitlib.resources`.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

import gaitlib

from gaitlib.resources import ResourceNotFoundError, resolve

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

REPO = Path(__file__).resolve().parents[2]
NOTEBOOKS = sorted((REPO / "notebooks").glob("*.ipynb"))
CELL_TIMEOUT_S = 300


def execute(notebook, monkeypatch, cwd: Path) -> None:
    """Run every cell in a fresh python3 kernel started in ``cwd``, Agg backend.

    The kernel imports the same ``gaitlib`` as this test process (the installed package, or the
    worktree on ``PYTHONPATH`` during development), never by the kernel's working directory.
    """
    monkeypatch.setenv("MPLBACKEND", "Agg")
    package_root = str(Path(gaitlib.__file__).resolve().parents[1])
    path = os.pathsep.join(p for p in (package_root, os.environ.get("PYTHONPATH", "")) if p)
    monkeypatch.setenv("PYTHONPATH", path)
    client = nbclient.NotebookClient(
        notebook,
        timeout=CELL_TIMEOUT_S,
        kernel_name="python3",
        resources={"metadata": {"path": str(cwd)}},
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


def test_a_failing_cell_fails_the_run(monkeypatch, tmp_path):
    """The runner used below reports an exception in any cell as an error (no silent pass)."""
    notebook = nbformat.v4.new_notebook(
        cells=[nbformat.v4.new_code_cell("x = 1"), nbformat.v4.new_code_cell("1 / 0")]
    )
    with pytest.raises(nbclient.exceptions.CellExecutionError, match="ZeroDivisionError"):
        execute(notebook, monkeypatch, tmp_path)


def test_the_kernel_starts_outside_the_checkout(monkeypatch, tmp_path):
    """The notebooks' working directory holds no checkout folders to lean on."""
    notebook = nbformat.v4.new_notebook(
        cells=[
            nbformat.v4.new_code_cell(
                "from pathlib import Path\n"
                "assert not Path('library').exists() and not Path('recipes').exists()\n"
                f"assert Path.cwd().resolve() == Path({str(tmp_path.resolve())!r})"
            )
        ]
    )
    execute(notebook, monkeypatch, tmp_path)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes_without_errors_from_an_empty_folder(path, monkeypatch, tmp_path):
    """Every cell runs without raising in a kernel started in an empty folder, on the shipped
    gait library found through the package."""
    try:
        resolve("libraries", "paper")
    except ResourceNotFoundError as err:
        pytest.skip(f"the notebooks read the shipped library: {err}")
    notebook = nbformat.read(path, as_version=4)
    try:
        execute(notebook, monkeypatch, tmp_path)
    except nbclient.exceptions.CellExecutionError as err:
        pytest.fail(f"{path.name} failed:\n{err}")
