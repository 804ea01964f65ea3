"""CDR bytes of many ROS 2 messages of one fixed layout at once, from mcap_ros2's encoding of one template.

mcap_ros2's serializer (the one its MCAP writer uses) walks every field of a
message in Python, about 100 µs for an Odometry, far more than the
simulation's 5 µs a step. A message whose strings and sequence lengths do not
change from message to message (our topics: fixed frame ids, four thrusters,
six markers) has the same bytes everywhere but in its numbers. So mcap_ros2
encodes one template whose numeric fields hold marker values, each field's
offset is found by its marker's bytes (each must occur exactly once), and a
block of messages is the template repeated with the numbers written into
those offsets by numpy. The tests decode the result with an independent
reader (rosbags).
"""
from __future__ import annotations

import random
import struct
from typing import TYPE_CHECKING

import numpy as np
from mcap_ros2._dynamic import serialize_dynamic  # the serializer of mcap_ros2.writer.Writer

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable

    from numpy.typing import NDArray

    from qauv.studies.ros2.topics import Message

    #: mcap_ros2's encoder of a type: message -> CDR bytes.
    Encode = Callable[[Message], bytes]

#: numpy dtype of each slot kind: a float64 or float32 field, and a time stamp's int32 sec and uint32 nanosec.
KINDS = {"f8": np.dtype("<f8"), "f4": np.dtype("<f4"), "i4": np.dtype("<i4"), "u4": np.dtype("<u4")}
#: Decimal exponents of the markers of each float kind (well inside its range).
_EXPONENTS = {"f8": 200, "f4": 30}


def encoders(type_name: str, schema: str) -> dict[str, Encode]:
    """mcap_ros2's {type name: encode(message) -> bytes} of the schema text `schema` of `type_name`."""
    return serialize_dynamic(type_name, schema)


class FixedLayout:
    """The messages of `make` for blocks of values: make(floats, sec, nanosec) -> message dict.

    Parameters
    ----------
    encode : callable
        encode(message dict) -> CDR bytes (mcap_ros2's encoder of the type).
    make : callable
        make(values, sec, nanosec) -> the message, with `values` a sequence of floats placed in its float fields
        (each once, unchanged) and the stamp's sec and nanosec in its headers (if it has any).
    kinds : str or sequence of str
        The kind of each value's field: "f8" (float64) or "f4" (float32, e.g. a std_msgs/ColorRGBA).
    """

    def __init__(self, encode: Encode, make: Callable[[list[float], int, int], Message],
                 kinds: str | Iterable[str]) -> None:
        self.kinds = list(kinds)
        n_values = len(self.kinds)
        rng = random.Random(20261223)  # not numpy.random: the writer process imports less
        for _ in range(8):  # markers are random: a second draw if one happens to occur twice
            floats = [float(np.array(rng.uniform(1.0, 2.0) * 10.0 ** rng.randrange(-_EXPONENTS[k], _EXPONENTS[k]),
                                     KINDS[k])) for k in self.kinds]
            sec, nanosec = rng.randrange(1 << 29, 1 << 30), rng.randrange(1 << 29, 1 << 30)
            template = encode(make(floats, sec, nanosec))
            slots = list(zip(self.kinds, floats)) + [("i4", sec), ("u4", nanosec)]
            offsets = [_find(template, np.array([value], KINDS[kind]).tobytes()) for kind, value in slots[:n_values]]
            # every header's stamp: each occurrence of the sec and nanosec markers
            stamps = (_find_all(template, slots[-2]), _find_all(template, slots[-1]))
            if None not in offsets and len(stamps[0]) == len(stamps[1]):
                break
        else:
            raise ValueError("no unique marker bytes found for a message template")
        self.template = np.frombuffer(template, np.uint8)
        self.float_offsets = offsets
        self.stamp_offsets = stamps
        self.size = len(template)

    def encode(self, values: NDArray[np.float64], sec: NDArray[np.integer], nanosec: NDArray[np.integer],
               out: NDArray[np.uint8] | None = None) -> NDArray[np.uint8]:
        """(n, size) uint8: the CDR bytes of n messages; values (n, len(kinds)) float64 (rounded to float32 where
        their field is one), sec and nanosec (n,); written into `out`, an (n, size) uint8 view, when given."""
        if out is None:
            out = np.empty((len(values), self.size), np.uint8)
        out[:] = self.template
        for j, (offset, kind) in enumerate(zip(self.float_offsets, self.kinds)):
            out[:, offset:offset + KINDS[kind].itemsize].view(KINDS[kind])[:, 0] = values[:, j]
        for offsets, numbers, kind in zip(self.stamp_offsets, (sec, nanosec), ("i4", "u4")):
            for offset in offsets:
                out[:, offset:offset + 4].view(KINDS[kind])[:, 0] = numbers
        return out


def with_sequence(encode: Encode, message: Message, field: str, layout: FixedLayout,
                  make: Callable[[list[float], int, int], Message], values: NDArray[np.float64],
                  sec: NDArray[np.integer], nanosec: NDArray[np.integer]) -> bytes:
    """The CDR bytes of `message` (a dict) with its last field `field` a sequence of n messages of `layout`
    (FixedLayout; values (n, m), sec and nanosec (n,) as in its encode), e.g. a nav_msgs/Path of n poses.

    The sequence's bytes are the elements' own bytes (without their 4-byte encapsulation header) one after the
    other, after the message's bytes up to the sequence's length: exact where the elements start at the same
    alignment in the sequence as alone, which is checked against `encode` on the first two elements (make(values,
    sec, nanosec) -> element dict, as for `layout`); where not, `encode` encodes every element.
    """
    head = encode({**message, field: []})[:-4]  # up to the length of the empty sequence
    items = layout.encode(values, sec, nanosec)[:, 4:]

    def joined(k: int) -> bytes:
        return head + struct.pack("<I", k) + items[:k].tobytes()

    two = [make(values[k].tolist(), int(sec[k]), int(nanosec[k])) for k in range(min(2, len(values)))]
    if encode({**message, field: two}) == joined(len(two)):
        return joined(len(items))
    return encode({**message, field: [make(v.tolist(), int(a), int(b)) for v, a, b in zip(values, sec, nanosec)]})


def _find(data: bytes, pattern: bytes) -> int | None:
    """The offset of the one occurrence of `pattern` in `data`, None when it occurs 0 or several times."""
    first = data.find(pattern)
    return first if first >= 0 and data.find(pattern, first + 1) < 0 else None


def _find_all(data: bytes, slot: tuple[str, float]) -> list[int]:
    """Every offset of an int slot's marker (kind, value) in `data`."""
    pattern = np.array([slot[1]], KINDS[slot[0]]).tobytes()
    offsets, start = [], data.find(pattern)
    while start >= 0:
        offsets.append(start)
        start = data.find(pattern, start + 1)
    return offsets
