"""Names in messages: a suggestion for a misspelt instance, variable or key, the refusal of an unknown key, and the
article before a noun."""
from __future__ import annotations

import difflib

from qauv.errors import ConfigurationError

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Collection, Iterable, Mapping


def did_you_mean(name: str, known: Iterable[str]) -> str:
    """"; did you mean 'x'?" naming the closest of `known` to `name`, or "" when none is close.

    Parameters
    ----------
    name : str
        The name that was not found.
    known : iterable of str
        The names that exist.

    Returns
    -------
    str
        The suffix for an error message: the names that begin with `name` first (all of them, up to four), else
        difflib's closest match (similarity ratio at least 0.6).
    """
    known = list(known)
    longer = sorted(k for k in known if k.startswith(name) and k != name)
    if len(longer) > 1:
        return f"; did you mean one of {', '.join(map(repr, longer[:4]))}{', ...' if len(longer) > 4 else ''}?"
    matches = longer or difflib.get_close_matches(name, known, n=1)
    return f"; did you mean {matches[0]!r}?" if matches else ""


def refuse_unknown_keys(table: Mapping[str, object], known: Collection[str], where: str) -> None:
    """Raise ConfigurationError "WHERE: unknown key 'k'; did you mean ...; expected one of ..." for the first key of
    `table` (in sorted order) that is not in `known`.

    Parameters
    ----------
    table : mapping
        A table read from a file (a system file, a sweep spec).
    known : collection of str
        The keys it may hold.
    where : str
        Where the table is, as the message names it (e.g. "system.toml: [output]").
    """
    unknown = sorted(set(table) - set(known))
    if unknown:
        raise ConfigurationError(f"{where}: unknown key {unknown[0]!r}{did_you_mean(unknown[0], known)}; expected one "
                                 f"of {', '.join(sorted(known))}")


def with_article(word: str) -> str:
    """`word` after its indefinite article: "an input", "a parameter".

    Parameters
    ----------
    word : str
        A causality or another noun.

    Returns
    -------
    str
    """
    return f"{'an' if word[0] in 'aeiou' else 'a'} {word}"
