"""`qauv run` with this package's outputs: qauv.cosim.commands.run, plus --mcap and --animate (docs/ros2.md).

--mcap writes DIR/run.mcap, the run as a ROS 2 recording (qauv.studies.ros2.recording), beside the simulation;
--mcap-rate thins it to a rate in Hz (default: every communication point). --animate writes DIR/animation.gif
(and DIR/animation.mp4 where imageio-ffmpeg is installed) after the run (qauv.studies.figures.animation), at
--animate-speed simulated seconds per second of film and --animate-fps frames per second. A system file's
[output] table may set the same (mcap, mcap_rate, animate, animate_speed, animate_fps); the command line wins.
Exit code 2, before anything runs, for an unknown [output] key or a value out of range.
"""
from qauv.cosim.commands import run as generic

HELP = generic.HELP
CONTAINED = generic.CONTAINED
__doc__ = f"{generic.__doc__}\n{__doc__}"  # noqa: A001  (`qauv run --help` shows both)

#: [output] keys: the type each takes (and the option of the same meaning).
OUTPUT_KEYS = {"mcap": bool, "mcap_rate": float, "animate": bool, "animate_speed": float, "animate_fps": float}


def add_arguments(parser):
    from qauv.studies.figures.animation_options import FPS, SPEED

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


def options(args):
    """The outputs asked for: the system file's [output] table, overridden by the command line; checked."""
    from qauv.cosim.engine.names import refuse_unknown_keys
    from qauv.cosim.formats.system_file import output_table
    from qauv.errors import ConfigurationError
    from qauv.studies.figures.animation_options import FPS, SPEED, check_rate

    table = output_table(args.system) if args.system is not None and args.system.suffix == ".toml" else {}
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
        if chosen[key] is not None or default is not None:
            chosen[key] = check_rate(float(default if chosen[key] is None else chosen[key]),
                                     f"--{key.replace('_', '-')}")
    return chosen


def _check_recorder():
    """ConfigurationError naming the extra to install when the MCAP writer's packages are missing."""
    from importlib.util import find_spec

    from qauv.errors import ConfigurationError

    missing = [name for name, module in (("mcap", "mcap"), ("mcap-ros2-support", "mcap_ros2")) if not find_spec(module)]
    if missing:
        raise ConfigurationError(f"--mcap needs {' and '.join(missing)}: pip install 'qauv-fmi[ros2]'")


def run(args):
    """qauv.cosim.commands.run.run with the outputs of `options` (checked first); 0."""
    chosen = options(args)
    args.outputs = lambda plan, out: outputs(plan, out, chosen)
    return generic.run(args)


def outputs(plan, out, chosen):
    """(observers, after) of qauv.cosim.commands.run for the outputs `chosen` (options())."""
    from qauv.errors import ConfigurationError
    from qauv.studies.ros2.recording import McapSink, reference_path, rows_between, vehicle_geometry

    vehicle = vehicle_geometry(plan)
    if chosen["animate"] and vehicle is None:
        raise ConfigurationError("--animate: the system has no instance plant with the QAUV plant's parameters "
                                 "(x0, y0, alpha, F_max)")
    observers = [McapSink(out / "run.mcap", rows_between(plan.step, chosen["mcap_rate"]), vehicle,
                          reference_path(plan))] if chosen["mcap"] else []

    def after(outcome):
        if chosen["mcap"]:
            print(f"wrote {out / 'run.mcap'}")
        if chosen["animate"]:
            from qauv.cosim.engine.results import read_result
            from qauv.studies.figures.animation import animate

            # the rows, where the run kept none (its report observed them as they came): result.csv read back
            result = outcome.result if outcome.result is not None else read_result(outcome.path)
            for path in animate(result, out, vehicle, chosen["animate_speed"], chosen["animate_fps"]):
                print(f"wrote {path}")
    return observers, after
