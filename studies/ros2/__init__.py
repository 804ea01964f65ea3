"""ROS 2 without ROS: the MCAP recording of a run, its topics, frames and CDR encoding.

The master's side (recording.py) needs no more than numpy; only the writer process (writer.py) loads the
optional `ros2` extra (mcap, mcap-ros2-support, zstandard), so that `qauv run` without `--mcap` runs without it.
"""
import struct

#: How the writer process's setup (JSON) is framed on its stdin: its length first.
SETUP = struct.Struct("<Q")
