"""The generated sections of docs/validation.md, from a `qauv paper --validate` output folder.

The document keeps its own text (the conclusion) and holds the reports between
the markers `<!-- generated:validation -->` … `<!-- /generated:validation -->`
(DIR/validation.md without its title) and `<!-- generated:sensitivity -->` …
(DIR/sensitivity/sensitivity.md); the figures go to figures/ beside the document.
"""
import re
import shutil
from os import PathLike
from pathlib import Path

from qauv.errors import ConfigurationError


def with_section(text: str, name: str, body: str) -> str:
    """`text` with the section between the `name` markers replaced by `body`."""
    pattern = re.compile(rf"(<!-- generated:{name} -->\n).*?(<!-- /generated:{name} -->)", re.S)
    if not pattern.search(text):
        raise ConfigurationError(f"no <!-- generated:{name} --> ... <!-- /generated:{name} --> markers in the text")
    return pattern.sub(lambda m: m.group(1) + body.rstrip("\n") + "\n" + m.group(2), text)


def update_docs(doc: str | PathLike[str], validation_md: str | PathLike[str],
                sensitivity_md: str | PathLike[str]) -> list[Path]:
    """Rewrite the generated sections of `doc` and copy the sensitivity figures beside it; the paths written.

    Parameters
    ----------
    doc : path
        The document (docs/validation.md) with both pairs of markers.
    validation_md, sensitivity_md : path
        DIR/validation.md and DIR/sensitivity/sensitivity.md of one `qauv paper --validate` run.

    Returns
    -------
    list of Path
    """
    doc, sensitivity_md = Path(doc), Path(sensitivity_md)
    validation = Path(validation_md).read_text().split("\n", 1)[1].lstrip("\n")  # without the title
    text = with_section(doc.read_text(), "validation", validation.replace("## ", "### "))
    text = with_section(text, "sensitivity", sensitivity_md.read_text())
    doc.write_text(text)
    figures = doc.parent / "figures"
    figures.mkdir(exist_ok=True)
    copied = [Path(shutil.copy(png, figures)) for png in sorted((sensitivity_md.parent / "figures").glob("*.png"))]
    return [doc] + copied
