"""examples/quickstart.ipynb runs top to bottom in a fresh kernel (the `executed_notebook` fixture
of command_line_runs.py) and shows what it says it shows."""

import nbformat


def test_the_quickstart_notebook_runs_and_prints_a_finite_rollout(executed_notebook):
    notebook = nbformat.read(executed_notebook, as_version=4)
    cells = [c for c in notebook.cells if c.cell_type == "code"]
    assert cells and all(c.execution_count for c in cells)  # every cell ran
    outputs = [o for c in cells for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    printed = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "return " in printed and "length " in printed
    assert any("image/png" in o.get("data", {}) for o in outputs)  # the learning curve
