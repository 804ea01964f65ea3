"""The bridge's wire format: one UDP datagram a message, a little-endian header, float64 values.

The format of docs/hardware-in-the-loop.md §4, defined here once.

Header, 20 bytes (struct "<4sHHqI"): magic b"QAUV", version (uint16, VERSION),
kind (uint16: INIT, STEP, REPLY or BYE), step number (int64; -1 for INIT and
BYE), count (uint32, the number of float64 values after the header). A
message is exactly 20 + 8 * count bytes.

- INIT and STEP, bridge -> peer: t (s), h (s), then the bridge's inputs (the
  plant's 12 states under STATE_NAMES' order). INIT is sent at the end of
  initialization (h = 0) for the command at the start time; STEP k for the
  communication step [t, t + h], k = 0, 1, ...
- REPLY, peer -> bridge: the 4 thrust commands F1..F4 (N), echoing the
  number of the request it answers (-1 for INIT).
- BYE, bridge -> peer: the run ended (no values).

Values cross the wire as their IEEE 754 bits, so a peer computes on exactly the
numbers the bridge holds. Standard library only: this module runs inside the
bridge FMU.
"""
from __future__ import annotations

import ipaddress
import math
import struct

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Iterable, Sequence

MAGIC = b"QAUV"
VERSION = 1
INIT, STEP, REPLY, BYE = 1, 2, 3, 4
#: The header's layout; HEADER.size is 20 bytes.
HEADER = struct.Struct("<4sHHqI")
#: Values in a REPLY: the thrust commands F1..F4.
N_COMMANDS = 4
#: The largest datagram read: anything longer is cut by the socket and refused as malformed.
MAX_DATAGRAM = 65536


def pack(kind: int, step: int, values: Sequence[float] = ()) -> bytes:
    """The datagram (bytes) of one message.

    Parameters
    ----------
    kind : int
        INIT, STEP, REPLY or BYE.
    step : int
        The step number (-1 for INIT and BYE).
    values : sequence of float
        The float64 values.

    Returns
    -------
    bytes
    """
    return HEADER.pack(MAGIC, VERSION, kind, step, len(values)) + struct.pack(f"<{len(values)}d", *values)


def unpack(data: bytes) -> tuple[int, int, tuple[float, ...]] | None:
    """(kind, step, values) of a datagram, or None when it is not a well-formed message of this version.

    Well formed: at least a header, magic MAGIC, version VERSION, a known kind and exactly
    20 + 8 * count bytes. The values may still be NaN or infinite (see `finite`).

    Parameters
    ----------
    data : bytes

    Returns
    -------
    tuple or None
        (kind, step, tuple of float).
    """
    if len(data) < HEADER.size:
        return None
    magic, version, kind, step, count = HEADER.unpack_from(data)
    if magic != MAGIC or version != VERSION or kind not in (INIT, STEP, REPLY, BYE) \
            or len(data) != HEADER.size + 8 * count:
        return None
    return kind, step, struct.unpack_from(f"<{count}d", data, HEADER.size)


def finite(values: Iterable[float]) -> bool:
    """Whether every value is a finite number (no NaN, no infinity).

    Parameters
    ----------
    values : sequence of float

    Returns
    -------
    bool
    """
    return all(math.isfinite(v) for v in values)


def checked_address(name: str, host: str, allow_remote: bool, remote_switch: str) -> str:
    """The IPv4 address `host` as text, checked for the bridge's or the peer's socket.

    Parameters
    ----------
    name : str
        What the error names, e.g. "parameter bind_host".
    host : str
        The address.
    allow_remote : bool
        Whether an address other than loopback is allowed.
    remote_switch : str
        The setting that allows it, named in the error (e.g. "set allow_remote = true").

    Returns
    -------
    str

    Raises
    ------
    ValueError
        For a host that is no IPv4 address, or one not loopback while `allow_remote` is false
        (docs/hardware-in-the-loop.md §5).
    """
    try:
        address = ipaddress.IPv4Address(host)
    except ValueError:
        raise ValueError(f"{name} = {host!r}: expected an IPv4 address such as 127.0.0.1") from None
    if not address.is_loopback and not allow_remote:
        raise ValueError(f"{name} = {host!r}: not a loopback address; {remote_switch} to use another interface "
                         "(docs/hardware-in-the-loop.md §5)")
    return str(address)
