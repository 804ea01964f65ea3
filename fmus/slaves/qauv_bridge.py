"""QAUVBridge: a stand-in for the controller that exchanges its inputs and outputs with a peer over UDP, as an
FMI 2.0 co-simulation slave (docs/hardware-in-the-loop.md).

Inputs: the plant's 12 outputs under their names. Outputs: the thrust commands
F1..F4 (the plant's inputs by name), the round trip of the last applied reply
and the counters of what came back. Each doStep(t, h) sends STEP k (t, h, the
12 inputs; k = 0, 1, ...) to the peer and waits up to `deadline` (s, wall
clock) for the REPLY of step k from the peer's address; exitInitializationMode
does the same with INIT for the command at the start time, as the controller
FMU computes one then. The first good reply is applied and held over
[t, t + h]. A step without one by the deadline is counted `missed` and holds
the last good command (or zero, hold_last = false). Every datagram read and
not applied is counted by why: `foreign` (from another address; never
answered), `malformed` (not a message of the wire format: size, magic,
version, kind, count), `non_finite` (a NaN or infinite thrust),
`duplicated` (a second reply for the step last applied), `wrong_step` (any
other step number: a late reply among them). The wire format is
fmus/slaves/wire.py. Standard library only.
"""
from __future__ import annotations

import select
import socket
import time

from ...plant import STATE_DOC, STATE_NAMES, STATE_UNITS
from . import wire
from .slave_support import QAUVSlave, Var, real

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Sequence
    from typing import Any

#: What the bridge counts, each an Integer output: name -> description.
COUNTERS = {
    "applied": "replies applied",
    "missed": "steps without a good reply by the deadline (the last good command, or zero, held)",
    "malformed": "datagrams of the peer refused: not a message of the wire format (size, magic, version, kind)",
    "non_finite": "replies of the peer refused: a thrust NaN or infinite",
    "duplicated": "replies of the peer refused: a second reply for the step last applied",
    "wrong_step": "replies of the peer refused: the number of another step (a late reply among them)",
    "foreign": "datagrams from an address other than the peer's, ignored and never answered",
}
#: The default UDP port of the peer (`qauv serve-controller` listens there by default).
PEER_PORT = 47470


class QAUVBridge(QAUVSlave):
    """The controller's place in the loop, taken by a peer process over UDP (loopback by default)."""

    description = "Network bridge for the QAUV: the controller's inputs and outputs exchanged with a peer over UDP"
    author = "qauv-fmi contributors"
    license = "MIT"
    VARIABLES = (
        tuple(real(n, "input", u, f"measured {d} (plant output {n}), sent to the peer")
              for n, u, d in zip(STATE_NAMES, STATE_UNITS, STATE_DOC))
        + tuple(real(f"F{i}", "output", "N", f"thrust command of thruster {i}: the peer's last applied reply")
                for i in range(1, 5))
        + (real("round_trip", "output", "s", "wall-clock time from request to the last applied reply"),)
        + tuple(Var(n, int, "output", "", d, 0) for n, d in COUNTERS.items())
        + (Var("peer_host", str, "parameter", "", "IPv4 address of the peer (loopback by default)", "127.0.0.1"),
           Var("peer_port", int, "parameter", "", "UDP port of the peer", PEER_PORT),
           Var("bind_host", str, "parameter", "", "IPv4 address the bridge binds (loopback by default; another "
               "needs allow_remote = true, see docs/hardware-in-the-loop.md §5)", "127.0.0.1"),
           Var("bind_port", int, "parameter", "", "UDP port the bridge binds (0: any free port)", 0),
           Var("allow_remote", bool, "parameter", "", "allow a bind_host or peer_host other than loopback", False),
           real("deadline", "parameter", "s", "wall-clock time a step waits for the peer's reply (> 0)", 0.005),
           Var("hold_last", bool, "parameter", "", "on a missed step hold the last good command (false: zero)",
               True))
    )
    #: The REPLY's command before any reply came, and on a miss with hold_last false.
    ZERO = (0.0,) * wire.N_COMMANDS

    sock: socket.socket | None = None
    _start_time = 0.0

    def output_values(self) -> Sequence[float]:
        return self.command + (self.round_trip,) if self.started else self.ZERO + (0.0,)

    def setup_experiment(self, start_time: float, stop_time: float | None, tolerance: float | None) -> None:
        self._start_time = start_time

    def start(self) -> None:
        if not self.deadline > 0:
            raise ValueError(f"parameter deadline = {self.deadline!r} s: expected a time > 0")
        for name in ("peer_port", "bind_port"):
            if not 0 <= getattr(self, name) <= 65535 or (name == "peer_port" and self.peer_port == 0):
                raise ValueError(f"parameter {name} = {getattr(self, name)!r}: expected a UDP port "
                                 f"({'1' if name == 'peer_port' else '0'}..65535)")
        peer = (self._address("peer_host"), self.peer_port)
        bind = (self._address("bind_host"), self.bind_port)
        self.close()
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.sock.bind(bind)
        except OSError as error:
            self.close()
            raise ValueError(f"parameter bind_host:bind_port = {bind[0]}:{bind[1]}: cannot bind ({error})") from None
        self.sock.setblocking(False)
        self.peer = peer
        self.command, self.round_trip, self.k, self.last_applied = self.ZERO, 0.0, 0, None
        for name in COUNTERS:
            setattr(self, name, 0)

    def initialize(self) -> None:
        self.exchange(wire.INIT, -1, self._start_time, 0.0, self.inputs(self._start_time)[0])

    def step(self, t: float, h: float, states: tuple[float, ...]) -> Sequence[float]:
        self.exchange(wire.STEP, self.k, t, h, states)
        self.k += 1
        return self.command + (self.round_trip,)

    def exchange(self, kind: int, k: int, t: float, h: float, states: Sequence[float]) -> None:
        """Send request k and apply the peer's first good reply by the deadline, else count the step missed."""
        sent = time.monotonic()
        end = sent + self.deadline
        # the pyright ignores of self.sock here and in _receive: start() has bound it before any exchange
        try:
            self.sock.sendto(wire.pack(kind, k, (t, h, *states)), self.peer)  # pyright: ignore[reportOptionalMemberAccess]
        except OSError:  # nothing sent (no route, say): no reply can come
            end = sent
        while True:
            remaining = end - time.monotonic()
            if remaining <= 0 or not select.select([self.sock], [], [], remaining)[0]:  # pyright: ignore[reportArgumentType]
                break
            reply = self._receive(k)
            if reply is not None:
                self.command, self.round_trip, self.last_applied = reply, time.monotonic() - sent, k
                self.applied += 1
                return
        self.missed += 1
        if not self.hold_last:
            self.command = self.ZERO

    def _receive(self, k: int) -> tuple[float, ...] | None:
        """The thrusts of the first good REPLY of step k among the datagrams waiting, or None; counts the others."""
        while True:
            try:
                data, source = self.sock.recvfrom(wire.MAX_DATAGRAM)  # pyright: ignore[reportOptionalMemberAccess]
            except (BlockingIOError, InterruptedError):
                return None
            except OSError:  # an ICMP error queued on the socket, say
                continue
            if source != self.peer:
                self.foreign += 1
                continue
            message = wire.unpack(data)
            if message is None or message[0] != wire.REPLY or len(message[2]) != wire.N_COMMANDS:
                self.malformed += 1
            elif message[1] != k:
                if message[1] == self.last_applied:
                    self.duplicated += 1
                else:
                    self.wrong_step += 1
            elif not wire.finite(message[2]):
                self.non_finite += 1
            else:
                return tuple(message[2])

    def terminate(self) -> None:
        """Tell the peer the run ended (BYE) and close the socket."""
        if self.sock is not None:
            try:
                self.sock.sendto(wire.pack(wire.BYE, -1), self.peer)
            except OSError:
                pass
        self.close()

    def close(self) -> None:
        if self.sock is not None:
            self.sock.close()
            self.sock = None

    def snapshot(self) -> dict[str, Any]:
        return {"command": list(self.command), "round_trip": self.round_trip, "k": self.k,
                "last_applied": self.last_applied, "counters": {n: getattr(self, n) for n in COUNTERS}}

    def restore(self, snapshot: dict[str, Any]) -> None:
        self.command, self.round_trip = tuple(snapshot["command"]), snapshot["round_trip"]
        self.k, self.last_applied = snapshot["k"], snapshot["last_applied"]
        for name, value in snapshot["counters"].items():
            setattr(self, name, value)

    def _address(self, parameter: str) -> str:
        """The address the host parameter `parameter` names, refused unless it is loopback or allow_remote."""
        return wire.checked_address(f"parameter {parameter}", getattr(self, parameter), self.allow_remote,
                                    "set allow_remote = true")
