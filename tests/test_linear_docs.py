"""docs/linearization.md runs as written: every ```python block, in order, in one namespace.

The blocks carry their own checks (the LQR example asserts its closed-loop
eigenvalues, its decay and its thrust range). They run in a folder holding
fmus/QAUVPlant.fmu, the file `qauv build` writes, freshly built from this tree.
"""
import re
import shutil
from pathlib import Path

import matplotlib

DOC = Path(__file__).resolve().parents[1] / "docs" / "linearization.md"


def python_blocks(text):
    return re.findall(r"^```python\n(.*?)^```$", text, flags=re.S | re.M)


def test_documented_examples_run(plant_fmu, tmp_path, monkeypatch):
    matplotlib.use("Agg")
    (tmp_path / "fmus").mkdir()
    shutil.copy(plant_fmu, tmp_path / "fmus" / "QAUVPlant.fmu")
    monkeypatch.chdir(tmp_path)
    blocks = python_blocks(DOC.read_text())
    assert len(blocks) == 5, f"{DOC.name}: found {len(blocks)} python blocks, expected 5"
    namespace = {}
    for number, block in enumerate(blocks, start=1):
        exec(compile(block, f"{DOC.name}, python block {number}", "exec"), namespace)
