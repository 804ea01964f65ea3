"""The FMI variable types the master exchanges: each type's FMI call, buffer slot, range and result.csv column.

FMI 2.0: Real (double), Integer and Enumeration (int32), Boolean, String. FMI 3.0
(docs/fmi3.md §3): Float64, Float32, Int8 ... UInt64, Boolean, String and
Enumeration, whose values are Int64 (fmi3GetInt64/fmi3SetInt64). Binary, Clock
and array variables are not exchanged.

Each type's values live in a buffer row in their own C type (`slot`, a numpy
dtype), so that one raw fmi3Get/Set call of a type moves them with no
conversion; Booleans sit in int32 slots (fmi2Boolean; an fmi3Boolean is
converted from and to its one byte). result.csv writes every number exactly
(`csv`: the csv_sink column letter; Int64 and UInt64 travel as their 64 bits,
never as a float64).
"""
from __future__ import annotations

from dataclasses import dataclass

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from fmpy.model_description import ModelVariable


@dataclass(frozen=True)
class ValueType:
    """One FMI type as the master moves it.

    kind: the transfer family (values of one kind of one instance are read by one call);
    call: the type in the FMI function's name (fmi2GetReal, fmi3GetInt64);
    slot: numpy dtype of its buffer slot ('' for String);
    csv: csv_sink column letter (r, i, l, u, b, s);
    low, high: the integer range (None for the others).
    """

    kind: str
    call: str
    slot: str
    csv: str
    low: int | None = None
    high: int | None = None


def _integer(name: str, kind: str | None = None) -> ValueType:
    """The ValueType of integer type `name` ('Int8' ... 'UInt64'; FMI 2.0's 'Integer' is an Int32)."""
    bits = 32 if name == "Integer" else int(name.removeprefix("U").removeprefix("Int"))
    signed = not name.startswith("U")
    low, high = (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)
    slot = f"{'i' if signed else 'u'}{bits // 8}"
    csv = {"i8": "l", "u8": "u"}.get(slot, "i")
    return ValueType(kind or name.lower(), name, slot, csv, low, high)


#: FMI 2.0 types by name.
FMI2 = {
    "Real": ValueType("real", "Real", "f8", "r"),
    "Integer": _integer("Integer", "integer"),
    "Enumeration": _integer("Integer", "integer"),
    "Boolean": ValueType("boolean", "Boolean", "i4", "b"),
    "String": ValueType("string", "String", "", "s"),
}
#: FMI 3.0 types by name (Int32 moves as FMI 2.0's Integer does, and connects to it).
FMI3 = {
    "Float64": ValueType("real", "Float64", "f8", "r"),
    "Float32": ValueType("float32", "Float32", "f4", "r"),
    **{name: _integer(name, "integer" if name == "Int32" else None)
       for name in ("Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64")},
}
FMI3.update(Enumeration=FMI3["Int64"], Boolean=FMI2["Boolean"], String=FMI2["String"])
#: Buffer slot dtypes in row order: widest first, so that every slot is aligned to its size.
SLOTS = ("f8", "i8", "u8", "f4", "i4", "u4", "i2", "u2", "i1", "u1")
#: The largest finite Float32.
FLOAT32_MAX = 3.4028234663852886e38


def value_type(fmi_version: int, variable: ModelVariable) -> ValueType | None:
    """The ValueType of an fmpy model variable of an FMI 2.0 or 3.0 FMU, or None if the master does not exchange it.

    Parameters
    ----------
    fmi_version : int
        2 or 3.
    variable : fmpy.model_description.ModelVariable

    Returns
    -------
    ValueType or None
        None for Binary, Clock and (FMI 3.0) array variables.
    """
    if fmi_version == 3 and getattr(variable, "dimensions", None):
        return None
    return (FMI3 if fmi_version == 3 else FMI2).get(variable.type)


def exchanged_types(fmi_version: int) -> tuple[str, ...]:
    """The names of the types the master exchanges for an FMU of one FMI version.

    Parameters
    ----------
    fmi_version : int
        2 or 3.

    Returns
    -------
    tuple of str
        In table order (FMI2, FMI3).
    """
    return tuple(FMI3 if fmi_version == 3 else FMI2)
