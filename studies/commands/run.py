"""`qauv run` with this package's outputs: qauv.cosim.commands.run, plus --mcap and --animate (docs/ros2.md).

--mcap writes DIR/run.mcap, the run as a ROS 2 recording (qauv.studies.ros2.recording), beside the simulation;
--mcap-rate thins it to a rate in Hz (default: every communication point). --animate writes DIR/animation.gif
(and DIR/animation.mp4 where imageio-ffmpeg is installed) after the run (qauv.studies.figures.animation), at
--animate-speed simulated seconds per second of film and --animate-fps frames per second. A system file's
[output] table may set the same (mcap, mcap_rate, animate, animate_speed, animate_fps); the command line wins.
Exit code 2, before anything runs, for an unknown [output] key or a value out of range.
"""
import argparse
from importlib.util import find_spec
from typing import Any

from qauv.cosim.commands import run as generic
from qauv.cosim.engine.names import refuse_unknown_keys
from qauv.errors import ConfigurationError
from qauv.studies.figures.animation_options import FPS, SPEED, check_rate
from qauv.studies.run.outputs import PaperOutputs

CONTAINED = generic.CONTAINED
__doc__ = f"{generic.__doc__}\n{__doc__}"  # noqa: A001  (`qauv run --help` shows both)

#: [output] keys: the type each takes (and the option of the same meaning).
OUTPUT_KEYS = {"mcap": bool, "mcap_rate": float, "animate": bool, "animate_speed": float, "animate_fps": float}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    generic.add_arguments(parser)
    parser.add_argument("--mcap", action="store_true", default=None,
                        help="also write DIR/run.mcap, a ROS 2 recording (Foxglove, ros2 bag; docs/ros2.md)")
    parser.add_argument("--mcap-rate", type=float, metavar="HZ",
                        help="record at this rate (Hz; default: every communication step)")
    parser.add_argument("--animate", action="store_true", default=None,
                        help="also write DIR/animation.gif (and .mp4 with imageio-ffmpeg): the vehicle in 3-D")
    parser.add_argument("--animate-speed", type=float, metavar="S",
                        help=f"simulated seconds per second of film (> 0; default {SPEED:g})")
    parser.add_argument("--animate-fps", type=float, metavar="FPS",
                        help=f"frames per second of film (> 0; default {FPS:g})")


def options(args: argparse.Namespace) -> dict[str, Any]:
    """The outputs asked for: the system file's [output] table, overridden by the command line; checked."""
    table = {}
    if args.system is not None and args.system.suffix == ".toml":
        from qauv.cosim.formats.system_file import output_table  # inside: numpy, fmpy: only for a system file

        table = output_table(args.system)
    refuse_unknown_keys(table, OUTPUT_KEYS, f"{args.system} [output]")
    for key, value in table.items():
        kind = OUTPUT_KEYS[key]
        if isinstance(value, bool) != (kind is bool) or not isinstance(value, (bool, int, float)):
            raise ConfigurationError(f"{args.system}: [output] {key} = {value!r}: expected "
                                     f"{'true or false' if kind is bool else 'a number'}")
    chosen = {key: getattr(args, key) if getattr(args, key) is not None else table.get(key) for key in OUTPUT_KEYS}
    if chosen["mcap"]:
        _check_recorder()
    for key, default in (("animate_speed", SPEED), ("animate_fps", FPS), ("mcap_rate", None)):
        value = default if chosen[key] is None else chosen[key]
        if value is not None:
            chosen[key] = check_rate(float(value), f"--{key.replace('_', '-')}")
    return chosen


def _check_recorder():
    """ConfigurationError naming the extra to install when the MCAP writer's packages are missing."""
    extra = (("mcap", "mcap"), ("mcap-ros2-support", "mcap_ros2"), ("zstandard", "zstandard"))  # pyproject's ros2
    missing = [name for name, module in extra if not find_spec(module)]
    if missing:
        raise ConfigurationError(f"--mcap needs {' and '.join(missing)}: pip install 'qauv-fmi[ros2]'")


def run(args: argparse.Namespace) -> int:
    """qauv.cosim.commands.run.run with this package's outputs (qauv.studies.run.outputs.PaperOutputs: the
    figures and the summary, and those of `options`, checked first); 0."""
    args.outputs = PaperOutputs(args.system, options(args))
    return generic.run(args)
