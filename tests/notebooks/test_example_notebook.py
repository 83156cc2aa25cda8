"""docs/notebooks/example.ipynb (issue 30, item 5): shipped clean (nbformat 4, no outputs), it runs
top to bottom in a Jupyter kernel of this interpreter (nbclient + ipykernel, offline) without an
error, and its outputs show the fit converged, its parameters and the simulated design's display."""

import json
import sys

import pytest

from tests.conftest import ROOT

NOTEBOOK = ROOT / "docs" / "notebooks" / "example.ipynb"
nbformat = pytest.importorskip("nbformat", reason="the dev extra's nbformat")


def test_the_shipped_notebook_is_valid_and_has_no_outputs():
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(notebook)
    assert notebook.nbformat == 4
    code = [cell for cell in notebook.cells if cell.cell_type == "code"]
    assert code and all(cell.outputs == [] and cell.execution_count is None for cell in code)
    assert "import trajmatch" in code[0].source


def _kernel(tmp_path, monkeypatch):
    """A kernel manager for `sys.executable` (this environment's ipykernel), its spec, runtime
    files, IPython profile and temporary files in tmp_path, whatever kernels the machine has
    registered."""
    pytest.importorskip("ipykernel", reason="the dev extra's ipykernel")
    from jupyter_client.kernelspec import KernelSpecManager
    from jupyter_client.manager import KernelManager

    spec = tmp_path / "kernels" / "trajmatch-test"
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "trajmatch test", "language": "python"}))
    monkeypatch.setenv("JUPYTER_RUNTIME_DIR", str(tmp_path / "runtime"))
    monkeypatch.setenv("IPYTHONDIR", str(tmp_path / "ipython"))
    monkeypatch.setenv("MPLCONFIGDIR", str(tmp_path / "matplotlib"))
    (tmp_path / "tmp").mkdir()
    monkeypatch.setenv("TMPDIR", str(tmp_path / "tmp"))          # the notebook's scratch folder
    return KernelManager(kernel_name="trajmatch-test",
                         kernel_spec_manager=KernelSpecManager(kernel_dirs=[str(tmp_path / "kernels")]))


def _outputs(cell, kind: str) -> str:
    """Every output of `kind` (a MIME type, or "stream") of a cell, joined."""
    texts = []
    for output in cell.outputs:
        if kind == "stream" and output.output_type == "stream":
            texts.append(output.text)
        elif output.output_type in ("execute_result", "display_data") and kind in output.data:
            texts.append(output.data[kind])
    return "".join(texts)


def test_the_notebook_runs_and_shows_its_results(tmp_path, monkeypatch):
    nbclient = pytest.importorskip("nbclient", reason="the dev extra's nbclient")
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(notebook, km=_kernel(tmp_path, monkeypatch), timeout=300,
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()                   # CellExecutionError on the first cell that raises
    cells = {cell.id: cell for cell in notebook.cells if cell.cell_type == "code"}
    assert all(o.output_type != "error" for c in cells.values() for o in c.outputs)
    fit_html = _outputs(cells["cell-03"], "text/html")
    assert "<strong>OptimisationResult</strong> <code>converged</code>" in fit_html
    assert 'src="data:image/png;base64,' in fit_html
    assert f"<code>{tmp_path / 'tmp'}/trajmatch-notebook-" in fit_html      # the run folder, in the scratch
    printed = _outputs(cells["cell-04"], "stream")
    assert printed.startswith("status: converged\n")
    assert [line.split()[0] for line in printed.splitlines()[1:]] == ["m", "x_cm", "Ixx", "I", "C_A_scale"]
    assert _outputs(cells["cell-06"], "image/png")            # the plot of q
    assert "<strong>SimulationResult</strong> <code>ok</code>" in _outputs(cells["cell-08"], "text/html")
    assert _outputs(cells["cell-09"], "text/plain") == "'v'"
    assert list((tmp_path / "tmp").iterdir()) == []         # its scratch folder removed
