"""The notebooks under ``notebooks/`` run top to bottom and are committed without outputs.

Each notebook is executed in short mode (``ROTTO_NOTEBOOK_SHORT=1``) with a headless
matplotlib backend, in a ``python3`` kernel that runs this test's own interpreter.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import nbclient
import nbformat
import pytest
from jupyter_client.kernelspec import KernelSpecManager
from jupyter_client.manager import KernelManager

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK_DIR = ROOT / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
KERNEL_NAME = "python3"
CELL_TIMEOUT = 300  # s, per cell


def _kernel_manager() -> KernelManager:
    """A ``python3`` kernel manager bound to ``sys.executable``.

    With no kernel directories, ``python3`` resolves to ipykernel's built-in spec, whose
    argv is ``[sys.executable, "-m", "ipykernel_launcher", ...]``; a kernelspec installed
    elsewhere (user, system, another environment) cannot shadow it.
    """
    ksm = KernelSpecManager(kernel_dirs=[])
    km = KernelManager(kernel_name=KERNEL_NAME, kernel_spec_manager=ksm)
    argv = km.kernel_spec.argv
    assert os.path.realpath(argv[0]) == os.path.realpath(sys.executable), argv
    return km


def test_notebooks_exist() -> None:
    assert NOTEBOOKS, f"no notebooks found in {NOTEBOOK_DIR}"


@pytest.mark.notebook
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_runs(path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # The kernel inherits this environment: short mode, no GUI, the repo importable.
    monkeypatch.setenv("ROTTO_NOTEBOOK_SHORT", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    pythonpath = os.environ.get("PYTHONPATH")
    monkeypatch.setenv(
        "PYTHONPATH", str(ROOT) if not pythonpath else os.pathsep.join([str(ROOT), pythonpath])
    )
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(
        nb,
        km=_kernel_manager(),
        kernel_name=KERNEL_NAME,
        timeout=CELL_TIMEOUT,
        allow_errors=False,
        resources={"metadata": {"path": str(NOTEBOOK_DIR)}},
    )
    try:
        client.execute()
    except nbclient.exceptions.CellExecutionError as exc:
        pytest.fail(f"{path.name}: a cell raised\n{exc}", pytrace=False)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_committed_without_outputs(path: Path) -> None:
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    dirty = [
        i
        for i, cell in enumerate(nb.cells)
        if cell.cell_type == "code" and (cell.get("outputs") or cell.get("execution_count"))
    ]
    assert not dirty, (
        f"{path.name}: code cells {dirty} have outputs or execution counts; clear them "
        "before committing (e.g. jupyter nbconvert --clear-output --inplace)"
    )
