"""Misbehaving peers of QAUVBridge.fmu, each a real process serving our controller (qauv.fmus.controller_peer).

python bridge_peers.py MODE [ARG]: binds 127.0.0.1 on a free port, prints
`serving on HOST:PORT`, serves one run (until the bridge's BYE) and prints a
JSON line of what it did. MODE:

- sleepy SECONDS: the reply to every 10th step (k = 9, 19, ...) is sent SECONDS late;
- hostile: before each good reply it sends the bridge random bytes, an oversized
  datagram, the reply with a NaN thrust, the reply of another step, and three
  replies of other thrusts from another port (a flood); after it, the good reply
  again (a duplicate). The flood socket must never receive anything.
"""
import json
import math
import os
import socket
import sys
import time

from qauv.fmus.controller_peer import ControllerPeer, open_socket, send_reply, serve
from qauv.fmus.slaves import wire

#: Datagrams of the flood per request, from a port other than the peer's.
FLOOD = 3


def sleepy(seconds):
    def reply(sock, address, step, commands):
        if step % 10 == 9 and step >= 0:  # not the INIT (step -1)
            time.sleep(seconds)
        send_reply(sock, address, step, commands)
    return reply, lambda: {}


def hostile():
    flood = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    flood.bind(("127.0.0.1", 0))
    flood.setblocking(False)

    def reply(sock, address, step, commands):
        sock.sendto(os.urandom(37), address)
        sock.sendto(wire.pack(wire.REPLY, step, commands) + b"\0" * 60000, address)
        sock.sendto(wire.pack(wire.REPLY, step, (commands[0], math.nan, commands[2], commands[3])), address)
        sock.sendto(wire.pack(wire.REPLY, step + 7, commands), address)
        for _ in range(FLOOD):
            flood.sendto(wire.pack(wire.REPLY, step, (99.0,) * 4), address)
        send_reply(sock, address, step, commands)
        send_reply(sock, address, step, commands)

    def report():
        """How many datagrams the flood's port received (the bridge must answer none)."""
        received = 0
        while True:
            try:
                flood.recv(wire.MAX_DATAGRAM)
            except BlockingIOError:
                return {"flood_received": received}
            received += 1
    return reply, report


if __name__ == "__main__":
    mode = sys.argv[1]
    reply, report = sleepy(float(sys.argv[2])) if mode == "sleepy" else hostile()
    peer = ControllerPeer()
    peer.warm_up()
    with open_socket("127.0.0.1", 0) as sock:
        print("serving on {}:{}".format(*sock.getsockname()), flush=True)
        counts = serve(sock, peer, once=True, reply=reply)
    time.sleep(0.2)  # anything the bridge might still send the flood's port
    print(json.dumps({"steps": counts.steps, "initialized": counts.initialized, **report()}), flush=True)
