"""The README's Python snippets run as written, in order, in one namespace.

The snippets run in the whole suite only (``slow``): they trim, linearise and fly the
hawkmoth and the RoboBee, each compiled afresh in this file's worker.
"""

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def snippets() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), re.S)


def test_readme_opens_with_the_two_quickstart_commands():
    text = README.read_text()
    block = re.search(r"```bash\n(.*?)```", text, re.S)
    assert text.index("```bash") < text.index("\n## ")
    assert block.group(1).strip().splitlines() == [
        'pip install -e . && flapjax report hawkmoth --out report',
        'pip install -e ".[dev]" && python3 -m pytest -q',
    ]


@pytest.mark.slow
def test_readme_python_snippets_run_as_written():
    blocks = snippets()
    assert len(blocks) >= 2
    namespace: dict = {}
    for k, code in enumerate(blocks):
        exec(compile(code, f"README.md python snippet {k + 1}", "exec"), namespace)
    assert namespace["big"].shape == (4, 6)
    assert namespace["traj"].converged and namespace["orbit"].converged
    assert namespace["flight"].converged and namespace["trim"].converged
    assert bool(namespace["run"].converged) and namespace["run"].y.shape[1] == 13


@pytest.mark.slow
def test_readme_quotes_the_error_the_command_prints(capsys):
    from flapjax.cli import main

    quoted = re.search(r"`(flapjax sweep: error: [^`]*)`", README.read_text()).group(1)
    assert main(["sweep", "hawkmoth", "--input", "alpha_amp", "--values", "95"]) == 2
    assert capsys.readouterr().err.strip() == quoted
