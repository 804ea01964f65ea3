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
from dataclasses import dataclass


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


def _integer(kind, call, bits, signed):
    low, high = (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)
    slot = f"{'i' if signed else 'u'}{bits // 8}"
    csv = "l" if slot == "i8" else "u" if slot == "u8" else "i"
    return ValueType(kind, call, slot, csv, low, high)


_INT32 = _integer("integer", "Integer", 32, True)
#: FMI 2.0 types by name.
FMI2 = {
    "Real": ValueType("real", "Real", "f8", "r"),
    "Integer": _INT32,
    "Enumeration": _INT32,
    "Boolean": ValueType("boolean", "Boolean", "i4", "b"),
    "String": ValueType("string", "String", "", "s"),
}
#: FMI 3.0 types by name.
FMI3 = {
    "Float64": ValueType("real", "Float64", "f8", "r"),
    "Float32": ValueType("float32", "Float32", "f4", "r"),
    **{f"{'' if signed else 'U'}Int{bits}": _integer("integer" if (bits, signed) == (32, True)
                                                     else f"{'' if signed else 'u'}int{bits}",
                                                     f"{'' if signed else 'U'}Int{bits}", bits, signed)
       for bits in (8, 16, 32, 64) for signed in (True, False)},
    "Boolean": ValueType("boolean", "Boolean", "i4", "b"),
    "String": ValueType("string", "String", "", "s"),
}
FMI3["Enumeration"] = FMI3["Int64"]
#: Buffer slot dtypes in row order: widest first, so that every slot is aligned to its size.
SLOTS = ("f8", "i8", "u8", "f4", "i4", "u4", "i2", "u2", "i1", "u1")
#: The largest finite Float32.
FLOAT32_MAX = 3.4028234663852886e38


def value_type(fmi_version, variable):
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


def exchanged_types(fmi_version):
    """The names of the types the master exchanges for an FMU of `fmi_version` (2 or 3), in table order."""
    return tuple(FMI3 if fmi_version == 3 else FMI2)
