"""The units the QAUV FMUs declare, as exponents of the SI base units (FMI 2.0 BaseUnit)."""

UNITS = {
    "1": {},  # dimensionless (a gain or a ratio)
    "m": {"m": 1},
    "rad": {"rad": 1},
    "s": {"s": 1},
    "m/s": {"m": 1, "s": -1},
    "rad/s": {"rad": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "rad/s2": {"rad": 1, "s": -2},
    "m2": {"m": 2},
    "rad2": {"rad": 2},
    "1/s": {"s": -1},
    "1/s2": {"s": -2},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N/s": {"kg": 1, "m": 1, "s": -3},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.s": {"kg": 1, "m": 1, "s": -1},
    "kg": {"kg": 1},
    "kg.m2": {"kg": 1, "m": 2},
    "N.s/m": {"kg": 1, "s": -1},
    "N.m.s": {"kg": 1, "m": 2, "s": -1},
    "N/m": {"kg": 1, "s": -2},
    "N/(m.s)": {"kg": 1, "s": -3},
    "N.m/(rad.s)": {"kg": 1, "m": 2, "s": -3, "rad": -1},
}
