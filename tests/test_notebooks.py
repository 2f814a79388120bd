"""Execute every notebook end to end (small grids) and check what it prints."""

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"

# notebook → strings its printed output must contain
EXPECTED = {
    "hawkmoth_control_effectiveness.ipynb": ["lift", "weight"],
    "hawkmoth_trim_and_stability.ipynb": ["hover trim converged", "closed-loop poles"],
    "free_flight_and_floquet.ipynb": ["hover trim converged: True", "orbit closes to"],
    "samara.ipynb": ["C_T / published", "hover trim converged: True", "settled: True"],
    "robobee.ipynb": ["pitch amplitude at the trim", "hover trim converged: True"],
    "split_cycle_mav.ipynb": ["hover frequency from trim", "non-zero pattern", "round trip"],
    "bat.ipynb": ["camber raises the cycle-averaged lift", "largest fit residual"],
    "wing_design.ipynb": ["gradient check", "power at trim fell from"],
}


def execute(path, timeout=600):
    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, timeout=timeout, kernel_name="python3",
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    return "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code"
                   for o in c.get("outputs", []))


def test_every_notebook_is_checked():
    assert sorted(p.name for p in NOTEBOOKS.glob("*.ipynb")) == sorted(EXPECTED)


@pytest.mark.slow  # each starts a kernel and compiles its analyses afresh
@pytest.mark.notebook
@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_notebook_executes(name):
    text = execute(NOTEBOOKS / name)
    for needle in EXPECTED[name]:
        assert needle in text, f"{name}: {needle!r} not printed"
