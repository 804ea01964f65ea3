"""The README states what the code does: its interface tables are those of the built FMUs."""
from pathlib import Path

from qauv.fmus.interface_doc import with_tables

README = Path(__file__).resolve().parent.parent / "README.md"


def test_readme_interface_tables_match_the_built_fmus(plant_fmu, controller_fmu, ocean_fmu):
    text = README.read_text()
    assert with_tables(text, [plant_fmu, controller_fmu, ocean_fmu]) == text, \
        "README interface tables differ from the FMUs: run python -m fmus.interface_doc README.md fmus/*.fmu"


def test_readme_gives_the_test_command_that_ci_runs():
    ci_lines = [line for line in (README.parent / ".ci" / "run").read_text().splitlines() if line.strip()]
    assert ci_lines[-1] == "pytest"
    assert "pip install '.[test]' && pytest" in README.read_text()
