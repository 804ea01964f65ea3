"""The documentation states what the code does.

Every fenced ```python block of docs/ runs, each on its own (a fresh namespace),
in a folder whose fmus/ holds freshly built FMUs, as `qauv build` writes them;
the blocks carry their own checks. A block under the line `<!-- test: slow -->`
is marked slow. The FMUs' interface tables in docs/fmus.md are those of the
built FMUs, the API reference names every public module, and the README stays
an overview that gives the test command CI runs.
"""
import importlib
import importlib.util
import pkgutil
import re
import shutil
from pathlib import Path

import matplotlib
import pytest

from qauv.fmus.packaging.interface_doc import with_tables

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
SLOW = "<!-- test: slow -->"
#: README lines outside the sections other pages take over (their short paragraphs count as at most this).
README_LINES, CAMPAIGN_SECTIONS = 250, ("### `qauv sweep`", "### `qauv robustness`")


def python_blocks():
    """(id, source, slow) of every ```python block in docs/, in file and line order."""
    blocks = []
    for path in sorted(DOCS.rglob("*.md")):
        text = path.read_text()
        for match in re.finditer(r"^```python\n(.*?)^```$", text, flags=re.S | re.M):
            line = text.count("\n", 0, match.start()) + 1
            before = text[:match.start()].rstrip("\n").rsplit("\n", 1)[-1]
            blocks.append((f"{path.relative_to(DOCS)}:{line}", match.group(1), before.strip() == SLOW))
    return blocks


BLOCKS = python_blocks()


@pytest.fixture
def docs_workdir(tmp_path, monkeypatch, plant_fmu, controller_fmu, ocean_fmu):
    monkeypatch.setenv("QAUV_FMU_DIR", "fmus")
    (tmp_path / "fmus").mkdir()
    for fmu in (plant_fmu, controller_fmu, ocean_fmu):
        shutil.copy(fmu, tmp_path / "fmus")
    monkeypatch.chdir(tmp_path)
    matplotlib.use("Agg")
    return tmp_path


@pytest.mark.parametrize("source", [pytest.param(source, id=name, marks=[pytest.mark.slow] if slow else [])
                                    for name, source, slow in BLOCKS])
def test_documented_python_block_runs_on_its_own(source, docs_workdir, request):
    exec(compile(source, request.node.callspec.id, "exec"), {"__name__": "__docs__"})


def test_the_docs_have_python_blocks_in_the_guides():
    files = {name.split(":")[0] for name, _, _ in BLOCKS}
    assert {"python-api.md", "linearization.md"} <= files, files


def test_interface_tables_match_the_built_fmus(plant_fmu, controller_fmu, ocean_fmu):
    page = DOCS / "fmus.md"
    text = page.read_text()
    assert with_tables(text, [plant_fmu, controller_fmu, ocean_fmu]) == text, \
        "docs/fmus.md's interface tables differ from the FMUs: run " \
        "python -m qauv.fmus.packaging.interface_doc docs/fmus.md " \
        "fmus/QAUVPlant.fmu fmus/QAUVController.fmu fmus/OceanCurrent.fmu"


def public_modules():
    """Every module of the packages pyproject.toml installs whose dotted name has no part starting with '_' (the
    folders of package data it lists, which have no __init__.py, hold none)."""
    packages = [p for p in tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
                if importlib.import_module(p).__file__ is not None]
    names = list(packages)
    for package in packages:
        names += [f"{package}.{m.name}" for m in pkgutil.iter_modules(importlib.import_module(package).__path__)
                  if not m.ispkg]
    return [name for name in names if not any(part.startswith("_") for part in name.split("."))]


def test_the_api_reference_renders_every_public_module():
    documented = set(re.findall(r"^::: ([\w.]+)$", "\n".join(p.read_text() for p in (DOCS / "api").glob("*.md")),
                                flags=re.M))
    modules = public_modules()
    assert len(modules) > 50 and "qauv.cosim.engine.master" in modules
    missing = sorted(set(modules) - documented)
    assert not missing, f"docs/api/*.md: no '::: name' line for {missing}"
    unknown = sorted(name for name in documented - set(modules) if importlib.util.find_spec(name) is None)
    assert not unknown, f"docs/api/*.md names modules that do not exist: {unknown}"


def readme_overview_lines(text):
    """The README's lines outside the campaign sections (each from its heading to the next heading)."""
    kept, skipping, fenced = [], False, False
    for line in text.splitlines():
        fenced ^= line.startswith("```")
        if line.startswith("#") and not fenced:
            skipping = line.startswith(CAMPAIGN_SECTIONS)
        if not skipping:
            kept.append(line)
    return kept


def test_readme_is_an_overview():
    text = (ROOT / "README.md").read_text()
    present = sum(line.startswith(CAMPAIGN_SECTIONS) for line in text.splitlines())
    budget = README_LINES - 16 * present  # the campaign pages leave a short paragraph each
    assert len(readme_overview_lines(text)) <= budget
    for page in re.findall(r"\]\((docs/[^)#]+)", text):
        assert (ROOT / page).exists(), f"README links to {page}, which does not exist"


def test_readme_gives_the_set_up_commands_and_the_test_command_that_ci_runs():
    text = (ROOT / "README.md").read_text()
    assert "pip install . && qauv run" in text
    assert "pip install '.[test]' && pytest" in text
    ci = [line for line in (ROOT / ".ci" / "run").read_text().splitlines() if line.strip()]
    assert "pytest" in ci, "CI runs the README's test command"


PAGES = [*DOCS.rglob("*.md"), ROOT / "README.md", ROOT / "CONTRIBUTING.md", ROOT / "CHANGELOG.md"]


@pytest.mark.parametrize("page", sorted(p.relative_to(ROOT).as_posix() for p in PAGES))
def test_every_code_fence_is_closed(page):
    """A fence is a line of its own (```, or ``` and a language), and they come in pairs."""
    lines = (ROOT / page).read_text().splitlines()
    fences = [k + 1 for k, line in enumerate(lines) if "```" in line]
    malformed = [k for k in fences if not re.fullmatch(r"```[\w-]*", lines[k - 1])]
    assert not malformed and len(fences) % 2 == 0, f"{page}: fences at lines {fences}, malformed {malformed}"
