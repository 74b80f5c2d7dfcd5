"""The example notebook runs as shipped (nbclient executes every cell)."""

import nbformat
from nbclient import NotebookClient

from conftest import REPO


def test_the_example_notebook_executes():
    path = REPO / "examples" / "python_quickstart.ipynb"
    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}).execute()
    texts = []
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            assert out.get("output_type") != "error", out
            texts.append(out.get("text", "") + str(out.get("data", {}).get("text/plain", "")))
    joined = "\n".join(texts)
    assert "640 rows; 0 failed" in joined
    assert "impact_speed_kmh" in joined and "image/png" in str([c.get("outputs") for c in nb.cells])
