"""The notebooks run end to end and are kept in git without outputs.

Each notebook in ``notebooks/`` is executed with nbclient on the ``python3`` kernel (the
native ipykernel kernel of this interpreter; jupyter_client replaces the kernelspec's
``python`` by ``sys.executable``) from a copy in a temporary folder, so a run writes nothing
into the repository. The notebooks find ``problems/`` through ``LMI_GIMC_PROBLEMS``, set
here, because the copy does not live inside the repository (and the package may be installed
non-editable, as in ``.ci/run``).
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK_DIR = ROOT / "notebooks"
NOTEBOOKS = (
    "01_paper_reproduction.ipynb",
    "02_synthesis_methods.ipynb",
    "03_weight_sweeps.ipynb",
)
# Per-cell timeout (s): a hung cell fails the test; generous, as a loaded machine runs a
# cell several times slower (the notebooks take 15-35 s on an idle 2-core machine; their
# run time is a benchmark figure, not a test)
CELL_TIMEOUT = 300
# Figures each notebook draws (counted as image/png outputs; fewer means a figure did not
# render, e.g. a non-inline matplotlib backend): 01 the paper's Figures 7-11 equivalents
# plus γ(ε) and the design closed loop; 02 basis convergence, conditioning, times; 03 the
# 1-D sweep, three pairs of heat maps, the trade-off.
MIN_FIGURES = {
    "01_paper_reproduction.ipynb": 7,
    "02_synthesis_methods.ipynb": 3,
    "03_weight_sweeps.ipynb": 5,
}


def _code_cells(nb):
    return [c for c in nb.cells if c.cell_type == "code"]


def test_the_notebook_folder_holds_exactly_these_notebooks():
    assert sorted(p.name for p in NOTEBOOK_DIR.glob("*.ipynb")) == sorted(NOTEBOOKS)


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_committed_notebook_has_no_outputs(name):
    """Stale-output check: the committed file is valid, has no outputs and no execution
    counts, and names the python3 kernel."""
    nb = nbformat.read(NOTEBOOK_DIR / name, as_version=4)
    nbformat.validate(nb)
    assert nb.metadata.get("kernelspec", {}).get("name") == "python3"
    cells = _code_cells(nb)
    assert cells, f"{name} has no code cells"
    for i, cell in enumerate(cells):
        assert cell.outputs == [], f"{name}: code cell {i} has stored outputs"
        assert cell.execution_count is None, f"{name}: code cell {i} has an execution count"
    # nothing of an executed run left in the metadata either
    assert "widgets" not in nb.metadata
    assert all("execution" not in c.metadata for c in nb.cells)


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_uses_the_public_api_only(name):
    """No private name of lmi_gimc (``_x``) is imported or used."""
    nb = nbformat.read(NOTEBOOK_DIR / name, as_version=4)
    source = "\n".join(c.source for c in _code_cells(nb))
    assert "import lmi_gimc as lg" in source
    private = re.findall(r"\b(?:lg|lp|lmi_gimc(?:\.\w+)*)\._\w+", source)
    private += re.findall(r"from lmi_gimc[\w.]* import [^\n]*\b_\w+", source)
    assert not private, f"{name} uses private names: {private}"


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_executes(name, tmp_path, monkeypatch):
    work = tmp_path / name
    shutil.copyfile(NOTEBOOK_DIR / name, work)
    committed = (NOTEBOOK_DIR / name).read_bytes()
    monkeypatch.setenv("LMI_GIMC_PROBLEMS", str(ROOT / "problems"))
    nb = nbformat.read(work, as_version=4)
    client = NotebookClient(nb, timeout=CELL_TIMEOUT, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # raises CellExecutionError at the first failing cell

    outputs = [o for c in _code_cells(nb) for o in c.outputs]
    errors = [o for o in outputs if o.output_type == "error"]
    assert not errors, f"{name}: {[(o.ename, o.evalue) for o in errors]}"
    assert all(c.execution_count is not None for c in _code_cells(nb)), "a cell did not run"
    figures = sum("image/png" in o.get("data", {}) for o in outputs)
    assert figures >= MIN_FIGURES[name], f"{name}: {figures} figures rendered"
    # no traceback printed by a cell that caught its own exception
    text = json.dumps([o.get("text", "") for o in outputs if o.output_type == "stream"])
    assert "Traceback (most recent call last)" not in text
    # the run did not touch the committed notebook
    assert (NOTEBOOK_DIR / name).read_bytes() == committed
