"""The bridge's peer that runs our controller: what `qauv serve-controller` serves (docs/hardware-in-the-loop.md §3).

The controller is the controller FMU's own slave class (QAUVController or
QAUVBaseline of qauv.fmus.slaves), instantiated in this process and called as
the FMU's binding calls it: its parameters set, exitInitializationMode on an
INIT request, doStep(t, h) on each STEP request, the thrusts F1..F4 read from
its outputs. The same code on the same doubles (the wire carries their IEEE
bits) gives the same commands as the controller FMU in the master, bit for
bit. The wire format is qauv.fmus.slaves.wire.
"""
import importlib
import socket
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

from qauv.errors import ConfigurationError, SimulationError

from ..plant import STATE_NAMES
from .slaves import wire

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from .slaves.slave_support import QAUVSlave, Var

#: The controllers a peer can run: name -> (module of qauv.fmus.slaves, class).
CONTROLLERS = {"QAUVController": "qauv_controller", "QAUVBaseline": "qauv_baseline"}
#: The default address `qauv serve-controller` binds: the bridge's default peer (QAUVBridge's peer_port).
DEFAULT_BIND = ("127.0.0.1", 47470)


class ControllerPeer:
    """One of our controllers as the slave of its FMU, stepped on the bridge's requests.

    Parameters
    ----------
    name : str
        A key of CONTROLLERS.
    parameters : dict, optional
        {parameter name: value} set before each initialization (the FMU's defaults otherwise).
    """

    def __init__(self, name: str = "QAUVController", parameters: Mapping[str, object] | None = None) -> None:
        if name not in CONTROLLERS:
            raise ConfigurationError(f"controller = {name!r}: expected one of {', '.join(CONTROLLERS)}")
        self.cls: type[QAUVSlave] = getattr(importlib.import_module(f"qauv.fmus.slaves.{CONTROLLERS[name]}"), name)
        declared = {v.name: v for v in self.cls.VARIABLES if v.causality == "parameter"}
        self.parameters: dict[str, object] = {}
        for key, value in (parameters or {}).items():
            if key not in declared:
                raise ConfigurationError(f"{name} parameter {key!r}: no such parameter")
            self.parameters[key] = _typed(declared[key], value)
        self.slave: QAUVSlave | None = None

    def initialize(self, t0: float, states: Sequence[float]) -> tuple[float, ...]:
        """A new controller at start time t0 (s) on the 12 states; return its thrust commands F1..F4 (N)."""
        slave = self.cls(instance_name="peer")
        for key, value in self.parameters.items():
            setattr(slave, key, value)
        slave.setup_experiment(t0, None, None)
        self._set_states(slave, states)
        slave.exit_initialization_mode()
        self.slave = slave if slave.started else None
        self._raise_logged(slave, "exitInitializationMode", t0)
        return self.commands()

    def step(self, t: float, h: float, states: Sequence[float]) -> tuple[float, ...]:
        """doStep(t, h) on the 12 states at t; return the thrust commands F1..F4 (N) held over [t, t + h]."""
        if self.slave is None:
            raise SimulationError(f"STEP request at t = {t!r} s before an INIT: the controller is not initialized")
        self._set_states(self.slave, states)
        if not self.slave.do_step(t, h):
            self._raise_logged(self.slave, "doStep", t)
        return self.commands()

    def warm_up(self) -> None:
        """Initialize and step once on zero states (then forget it), so that a run's first requests are answered
        as fast as the others (the first call of the code imports and allocates)."""
        self.initialize(0.0, (0.0,) * len(STATE_NAMES))
        self.step(0.0, 0.01, (0.0,) * len(STATE_NAMES))
        self.slave = None

    def commands(self) -> tuple[float, ...]:
        """The controller's thrust commands F1..F4 (N) as it outputs them now."""
        return tuple(getattr(self.slave, f"F{i}") for i in range(1, 5))

    @staticmethod
    def _set_states(slave: "QAUVSlave", states: Sequence[float]) -> None:
        if len(states) != len(STATE_NAMES):
            raise SimulationError(f"{len(states)} states in a request: expected {len(STATE_NAMES)}")
        for key, value in zip(STATE_NAMES, states):
            setattr(slave, key, value)

    @staticmethod
    def _raise_logged(slave: "QAUVSlave", call: str, t: float) -> None:
        errors = [str(item.msg) for item in slave.log_queue if item.status.value >= 3]  # error, fatal
        slave.log_queue.clear()
        if errors:
            raise SimulationError(f"controller {call} at t = {t!r} s: {errors[-1]}")


def _typed(var: "Var", value: object) -> object:
    """`value` (a str from the command line, or a number) as the type of parameter `var`."""
    try:
        if var.type is bool and isinstance(value, str):
            if value.lower() not in ("true", "false", "1", "0"):
                raise ValueError(value)
            return value.lower() in ("true", "1")
        return var.type(value)
    except (TypeError, ValueError):
        raise ConfigurationError(f"parameter {var.name} = {value!r}: expected a {var.type.__name__}") from None


@dataclass
class PeerCounts:
    """What a peer served and refused since it started (numbers of datagrams)."""

    initialized: int = 0
    steps: int = 0
    refused: int = 0
    foreign: int = 0
    errors: list = field(default_factory=list)


def open_socket(host: str, port: int, allow_remote: bool = False) -> socket.socket:
    """A UDP socket bound to (host, port), refused on an address other than loopback without `allow_remote`.

    Parameters
    ----------
    host : str
        IPv4 address.
    port : int
        UDP port (0: any free port).
    allow_remote : bool
        Whether binding an interface other than loopback is allowed (docs/hardware-in-the-loop.md §5).

    Returns
    -------
    socket.socket
    """
    try:
        address = wire.checked_address("bind host", host, allow_remote, "pass --allow-remote")
    except ValueError as error:
        raise ConfigurationError(str(error)) from None
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.bind((address, port))
    except OSError as error:
        sock.close()
        raise ConfigurationError(f"bind {host}:{port}: {error}") from None
    return sock


def send_reply(sock: socket.socket, address: tuple[str, int], step: int, commands: Sequence[float]) -> None:
    """Answer request `step` of the bridge at `address` with the thrust commands (the default `reply` of serve).

    Parameters
    ----------
    sock : socket.socket
        The peer's socket.
    address : tuple
        The bridge's (host, port), where the request came from.
    step : int
        The request's step number, echoed.
    commands : sequence of float
        F1..F4 (N).
    """
    sock.sendto(wire.pack(wire.REPLY, step, commands), address)


def serve(sock: socket.socket, peer: ControllerPeer, bridge_host: str = "127.0.0.1", once: bool = False,
          reply: Callable[[socket.socket, tuple[str, int], int, Sequence[float]], None] = send_reply) -> PeerCounts:
    """Answer the bridge's requests on `sock` with `peer`'s commands until a BYE (with `once`) or Ctrl-C.

    Parameters
    ----------
    sock : socket.socket
        The bound UDP socket (`open_socket`).
    peer : ControllerPeer
    bridge_host : str
        The only IPv4 address whose requests are answered; others are counted `foreign`.
    once : bool
        Return after the first run's BYE; else wait for the next INIT.
    reply : callable
        reply(sock, address, step, commands) sends the answer (`send_reply`).

    Returns
    -------
    PeerCounts
    """
    counts = PeerCounts()
    while True:
        data, address = sock.recvfrom(wire.MAX_DATAGRAM)
        if address[0] != bridge_host:
            counts.foreign += 1
            continue
        message = wire.unpack(data)
        if message is None or message[0] == wire.REPLY or (message[0] != wire.BYE and len(message[2]) < 2) \
                or not wire.finite(message[2]):
            counts.refused += 1
            continue
        kind, step, values = message
        if kind == wire.BYE:
            if once:
                return counts
            continue
        t, h, states = values[0], values[1], values[2:]
        try:
            commands = peer.initialize(t, states) if kind == wire.INIT else peer.step(t, h, states)
        except SimulationError as error:
            counts.refused += 1
            counts.errors.append(str(error))
            print(f"qauv serve-controller: {error}", file=sys.stderr)
            continue
        if kind == wire.INIT:
            counts.initialized += 1
        else:
            counts.steps += 1
        reply(sock, address, step, commands)
