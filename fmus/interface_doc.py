"""Markdown tables of an FMU's interface, read from its modelDescription.xml.

The README's interface tables are this module's output for the built FMUs
(`python -m fmus.interface_doc fmus/QAUVPlant.fmu`), and a test keeps them so.
"""
import sys

from fmpy import read_model_description

_CAUSALITIES = ("input", "output", "parameter")


def interface_table(fmu_path):
    """One Markdown table per causality: name, type, unit, start value, description."""
    md = read_model_description(str(fmu_path))
    sections = []
    for causality in _CAUSALITIES:
        rows = [v for v in md.modelVariables if v.causality == causality]
        lines = [f"**{causality}s** ({len(rows)})", "", "| name | type | unit | start | description |",
                 "|---|---|---|---|---|"]
        lines += [f"| `{v.name}` | {v.type} | {v.unit or ''} | {'' if v.start is None else v.start} | "
                  f"{v.description} |" for v in rows]
        sections.append("\n".join(lines))
    return "\n\n".join(sections) + "\n"


if __name__ == "__main__":
    for path in sys.argv[1:]:
        print(interface_table(path))
