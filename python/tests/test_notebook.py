"""examples/e6.ipynb, executed as a reader runs it (from examples/, the FMUs
in ../dist), so it never goes stale: every cell must run without an error."""

import os
import shutil

import nbclient
import nbformat


def test_the_example_notebook_runs(tmp_path, fmus, workspace):
    # The repository's layout around the notebook, the FMUs the test exported as dist/.
    shutil.copytree(workspace / "scenarios", tmp_path / "scenarios")
    os.symlink(fmus, tmp_path / "dist")
    (tmp_path / "examples").mkdir()
    nb = nbformat.read(workspace / "examples/e6.ipynb", as_version=4)
    client = nbclient.NotebookClient(nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(tmp_path / "examples")}})
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    printed = "".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream")
    assert "mean crank speed 188." in printed and "<cosim.Study" in printed
