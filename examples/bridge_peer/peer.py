"""A peer of your own for QAUVBridge.fmu: standard library only (docs/hardware-in-the-loop.md §4).

Listens on 127.0.0.1:47470 (the bridge's default peer) and answers each request
of the bridge with four thrust commands from a surge-speed P law, a stand-in for
your controller. Run it, then the loop from the repository root:
    python examples/bridge_peer/peer.py &
    qauv run examples/bridge_peer/system.toml --stop-time 20
The wire format, copied here on purpose (an example must stand alone): a
little-endian header <4sHHqI (magic b"QAUV", version 1, kind, step, count) and
`count` float64 values. Requests (kind 1 INIT, 2 STEP): t, h, then the plant's
12 states x y z phi theta psi u v w p q r. Reply (kind 3): F1..F4 in N, echoing
the step number. Kind 4 (BYE): the run ended.
"""
import socket
import struct

HEADER = struct.Struct("<4sHHqI")
INIT, STEP, REPLY, BYE = 1, 2, 3, 4
U_REF, GAIN, F_MAX = 0.5, 40.0, 20.0  # surge speed (m/s), gain (N per m/s), thrust limit (N)


def command(states):
    """Four equal thrusts that push the surge speed u towards U_REF (your controller goes here)."""
    u = states[6]
    return [max(-F_MAX, min(F_MAX, GAIN * (U_REF - u)))] * 4


sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
sock.bind(("127.0.0.1", 47470))
while True:
    data, bridge = sock.recvfrom(65536)
    if len(data) < HEADER.size:
        continue
    magic, version, kind, step, count = HEADER.unpack_from(data)
    if magic != b"QAUV" or version != 1 or len(data) != HEADER.size + 8 * count:
        continue
    if kind == BYE:
        break
    if kind in (INIT, STEP) and count == 14:
        t, h, *states = struct.unpack_from("<14d", data, HEADER.size)
        sock.sendto(HEADER.pack(b"QAUV", 1, REPLY, step, 4) + struct.pack("<4d", *command(states)), bridge)
