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
import numpy as np

#: numpy dtype of each slot kind: a float64 or float32 field, and a time stamp's int32 sec and uint32 nanosec.
KINDS = {"f8": np.dtype("<f8"), "f4": np.dtype("<f4"), "i4": np.dtype("<i4"), "u4": np.dtype("<u4")}
#: Decimal exponents of the markers of each float kind (well inside its range).
_EXPONENTS = {"f8": 200, "f4": 30}


def encoders(type_name, schema):
    """mcap_ros2's {type name: encode(message) -> bytes} of the schema text `schema` of `type_name`."""
    from mcap_ros2._dynamic import serialize_dynamic  # the serializer of mcap_ros2.writer.Writer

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

    def __init__(self, encode, make, kinds):
        self.kinds = list(kinds)
        n_values = len(self.kinds)
        rng = np.random.default_rng(20261223)
        for _ in range(8):  # markers are random: a second draw if one happens to occur twice
            e = np.array([_EXPONENTS[k] for k in self.kinds])
            floats = [float(np.array(v, KINDS[k])) for v, k in
                      zip(rng.uniform(1.0, 2.0, n_values) * 10.0 ** rng.integers(-e, e), self.kinds)]
            sec, nanosec = int(rng.integers(1 << 29, 1 << 30)), int(rng.integers(1 << 29, 1 << 30))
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

    def encode(self, values, sec, nanosec):
        """(n, size) uint8: the CDR bytes of n messages; values (n, len(kinds)) float64 (rounded to float32 where
        their field is one), sec and nanosec (n,)."""
        n = len(values)
        out = np.tile(self.template, (n, 1))
        for j, (offset, kind) in enumerate(zip(self.float_offsets, self.kinds)):
            out[:, offset:offset + KINDS[kind].itemsize].view(KINDS[kind])[:, 0] = values[:, j]
        for offsets, numbers, kind in zip(self.stamp_offsets, (sec, nanosec), ("i4", "u4")):
            for offset in offsets:
                out[:, offset:offset + 4].view(KINDS[kind])[:, 0] = numbers
        return out


def _find(data, pattern):
    """The offset of the one occurrence of `pattern` in `data`, None when it occurs 0 or several times."""
    first = data.find(pattern)
    return first if first >= 0 and data.find(pattern, first + 1) < 0 else None


def _find_all(data, slot):
    """Every offset of an int slot's marker (kind, value) in `data`."""
    pattern = np.array([slot[1]], KINDS[slot[0]]).tobytes()
    offsets, start = [], data.find(pattern)
    while start >= 0:
        offsets.append(start)
        start = data.find(pattern, start + 1)
    return offsets
