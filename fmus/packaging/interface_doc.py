"""Markdown tables of an FMU's interface, read from its modelDescription.xml.

The interface tables of docs/fmus.md are this module's output for the built
FMUs, between the markers `<!-- interface:NAME -->` and `<!-- /interface:NAME -->`;
`python -m qauv.fmus.packaging.interface_doc docs/fmus.md fmus/QAUVPlant.fmu fmus/QAUVController.fmu
fmus/OceanCurrent.fmu` rewrites them, and a test keeps them in step with the FMUs.
"""
import re
import sys
from collections.abc import Iterable
from pathlib import Path

from fmpy import read_model_description

_CAUSALITIES = ("input", "output", "parameter")


def interface_table(fmu_path: str | Path) -> str:
    """One Markdown table per causality: name, type, unit, start value, description."""
    md = read_model_description(str(fmu_path), validate=False)
    sections = []
    for causality in _CAUSALITIES:
        rows = [v for v in md.modelVariables if v.causality == causality]
        lines = [f"{causality}s ({len(rows)}):", "", "| name | type | unit | start | description |",
                 "|---|---|---|---|---|"]
        lines += [f"| `{v.name}` | {v.type} | {v.unit or ''} | {'' if v.start is None else v.start} | "
                  f"{v.description} |" for v in rows]
        sections.append("\n".join(lines))
    return "\n\n".join(sections)


def with_tables(text: str, fmu_paths: Iterable[str | Path]) -> str:
    """`text` with the section between each FMU's interface markers replaced by its tables."""
    for path in fmu_paths:
        name = Path(path).stem
        pattern = re.compile(rf"(<!-- interface:{name} -->\n).*?(<!-- /interface:{name} -->)", re.S)
        if not pattern.search(text):
            raise ValueError(f"no <!-- interface:{name} --> ... <!-- /interface:{name} --> markers in the text")
        text = pattern.sub(lambda m: m.group(1) + interface_table(path) + "\n" + m.group(2), text)
    return text


if __name__ == "__main__":
    page = Path(sys.argv[1])
    page.write_text(with_tables(page.read_text(), sys.argv[2:]))
