"""`qauv serve-controller`: run our controller as the peer of the bridge FMU (QAUVBridge.fmu) over UDP.

The controller (QAUVController, any type, or QAUVBaseline) is the controller
FMU's own code, stepped on each request of the bridge exactly as the FMU steps
it in the master (qauv.fmus.controller_peer), so that the loop through the
bridge gives the direct loop's numbers. It binds --bind (default
127.0.0.1:47470, the bridge's default peer; port 0: any free port) and answers
only requests from --bridge (default 127.0.0.1). Binding an interface other
than loopback needs --allow-remote: anyone who can reach it can then read the
vehicle's states and, from the bridge's address, command its thrusters
(docs/hardware-in-the-loop.md §5). The line `serving NAME on HOST:PORT` says
it is ready; it serves until Ctrl-C (exit 130), or with --once until the
bridge's run ends, then prints what it served.
"""
import argparse
import ipaddress

from qauv.errors import ConfigurationError
from qauv.fmus.controller_peer import CONTROLLERS, DEFAULT_BIND, ControllerPeer, open_socket, serve


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--controller", choices=list(CONTROLLERS), default="QAUVController",
                        help="the controller to run (default QAUVController)")
    parser.add_argument("--type", type=int, choices=(1, 2, 3, 4),
                        help="controller type of QAUVController (sets controller_type; default 3)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="set a parameter of the controller, e.g. delta=-0.1 (repeatable)")
    parser.add_argument("--bind", default=f"{DEFAULT_BIND[0]}:{DEFAULT_BIND[1]}", metavar="HOST:PORT",
                        help="IPv4 address and UDP port to listen on (default %(default)s; port 0: any free port)")
    parser.add_argument("--bridge", default="127.0.0.1", metavar="HOST",
                        help="the only address whose requests are answered (default %(default)s)")
    parser.add_argument("--allow-remote", action="store_true",
                        help="allow --bind on an interface other than loopback (read the security note first)")
    parser.add_argument("--once", action="store_true", help="exit when the bridge's run ends")


def run(args: argparse.Namespace) -> int:
    """Serve until Ctrl-C or, with --once, the end of the bridge's run; 0."""
    parameters = {}
    for text in args.set:
        name, equals, value = text.partition("=")
        if not (equals and name):
            raise ConfigurationError(f"--set {text!r}: expected NAME=VALUE")
        parameters[name] = value
    if args.type is not None:
        parameters["controller_type"] = args.type
    host, colon, port = args.bind.rpartition(":")
    if not (colon and port.isdigit() and int(port) <= 65535):
        raise ConfigurationError(f"--bind {args.bind!r}: expected HOST:PORT, e.g. 127.0.0.1:47470")
    try:
        bridge = str(ipaddress.IPv4Address(args.bridge))
    except ValueError:
        raise ConfigurationError(f"--bridge {args.bridge!r}: expected an IPv4 address such as 127.0.0.1") from None
    peer = ControllerPeer(args.controller, parameters)
    peer.warm_up()
    with open_socket(host, int(port), args.allow_remote) as sock:
        bound = sock.getsockname()
        print(f"serving {args.controller} on {bound[0]}:{bound[1]}", flush=True)
        counts = serve(sock, peer, bridge, args.once)
    print(f"served {counts.initialized} run(s), {counts.steps} steps; refused {counts.refused} request(s), "
          f"ignored {counts.foreign} datagram(s) from other addresses", flush=True)
    return 0
