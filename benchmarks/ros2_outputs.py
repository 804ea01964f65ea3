"""Benchmark: what `qauv run --mcap` and `qauv run --animate` cost on the default 600-s mission (docs/ros2.md).

    python benchmarks/ros2_outputs.py [--repeat N] [--stop-time S] [--rates HZ ...] [--no-animation]

Prints, best of N, on the machine it names:
1. the simulation alone: the paper's closed loop under the master, in memory
   (no file), wall and CPU time;
2. the same run with the MCAP writer beside it at every step, and at each
   of --rates: the run's wall time (the master waits for the writer when its
   pipe is full), the writer process's CPU time, its ratio to the
   simulation's CPU time, the messages written and the file's size; and
   with the first row only recorded: what the writer process costs at any
   rate (its start-up, imports and set-up, and reading every row);
3. where the writer's time goes, in this process on the same rows: turning
   the rows into each topic's numbers and CDR bytes (numpy), and writing
   them with the block writer (qauv.studies.ros2.blocks: records, zstd
   chunks, indexes, summary), per message; for comparison, the same messages
   through the `mcap` library's Writer, one Python add_message a message;
4. the animation at its default settings (SPEED simulated s per s of film,
   FPS frames per s, SIZE pixels): frames, wall and CPU time, GIF size; and
   where imageio-ffmpeg is installed, the same with animation.mp4 (the
   default of `qauv run --animate` there): wall, CPU here and in ffmpeg.
"""
import argparse
import io
import resource
import sys
import tempfile
import time
from importlib.util import find_spec
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType, Writer

from qauv.cosim.commands.prebuild import build_stale
from qauv.cosim.engine.master import Master
from qauv.cosim.engine.plan import make_plan
from qauv.studies.figures.animation import FPS, SIZE, SPEED, animate
from qauv.studies.ros2.blocks import BlockWriter
from qauv.studies.ros2.recording import McapSink, reference_path, rows_between, vehicle_geometry
from qauv.studies.ros2.writer import CHUNK_BYTES, Recording
from qauv.studies.scenario import paper_system

sys.path.insert(0, str(Path(__file__).parent))
from machine import describe  # noqa: E402


def child_cpu():
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def cpu():
    return time.process_time()


def best(repeat, function):
    return min((function() for _ in range(repeat)), key=lambda r: r[0])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeat", type=int, default=3, help="runs of each kind; the fastest counts (default 3)")
    parser.add_argument("--stop-time", type=float, default=600.0, help="mission length in s (default 600)")
    parser.add_argument("--rates", type=float, nargs="*", default=[50.0, 10.0], metavar="HZ",
                        help="recording rates besides every step (default 50 10)")
    parser.add_argument("--no-animation", action="store_true", help="skip 4.")
    args = parser.parse_args(argv)
    system = paper_system(stop_time=args.stop_time)
    build_stale(system)
    plan = make_plan(system)
    print(f"machine: {describe()}")
    with tempfile.TemporaryDirectory(prefix="qauv_benchmark_") as tmp:
        result = report_recording(plan, args.repeat, [None, *args.rates, "first"], Path(tmp))
        if not args.no_animation:
            report_animation(plan, result, args.repeat, Path(tmp))
    return 0


def report_recording(plan, repeat, rates, folder):
    """1.-3. of the module docstring; returns the run's rows (a Result)."""
    def simulation():
        started = cpu()
        run = Master(plan).run(None)
        return run.wall_time, cpu() - started, run.result

    wall, sim_cpu, result = best(repeat, simulation)
    print(f"1. the simulation, in memory: {wall:.2f} s wall, {sim_cpu:.2f} s CPU ({plan.n_steps} steps)")
    vehicle, path = vehicle_geometry(plan), reference_path(plan)
    for rate in rates:
        every = rows_between(plan.step, rate) if rate != "first" else plan.n_steps + 1

        def recorded(every=every):
            children = child_cpu()
            run = Master(plan).run(None, observers=[McapSink(folder / "run.mcap", every, vehicle, path)])
            return run.wall_time, child_cpu() - children

        wall, writer = best(repeat, recorded)
        size = (folder / "run.mcap").stat().st_size
        label = ("every step" if rate is None else "the first row only (start-up, imports, set-up, the rows read)"
                 if rate == "first" else f"{rate:g} Hz")
        print(f"2. MCAP at {label}: run {wall:.2f} s wall; writer process {writer:.2f} s CPU = "
              f"{writer / sim_cpu:.1f} x the simulation's CPU; {size / 1e6:.2f} MB")
    # 3. in this process: the numbers and bytes of every block, then the block writer, then mcap's Writer on them
    setup = {"names": result.names, "info": {"step": plan.step}, "every": 1, "vehicle": vehicle, "path": path,
             "step": plan.step}
    recording = Recording(io.BytesIO(), setup)
    blocks = []

    def collect(times, dense, sparse=()):
        """Keep a block's messages, the dense ones' bytes made here (their fills)."""
        made = [(c, np.empty((len(times), size), np.uint8)) for c, size, _ in dense]
        for (_, _, fill), (_, data) in zip(dense, made):
            fill(data)
        blocks.append((times, made, sparse))

    recording.writer.add_rows = collect
    started = cpu()
    recording.write(result.data)
    encode = cpu() - started
    channels = len(recording.writer.channels)
    n = sum(len(times) * len(dense) + sum(len(rows) for _, rows, _ in sparse) for times, dense, sparse in blocks)
    started = cpu()
    writer = BlockWriter(io.BytesIO(), CHUNK_BYTES, "ros2", "qauv-fmi")
    for _ in range(channels):
        writer.register_channel("/", "cdr", 0)
    for times, dense, sparse in blocks:
        writer.add_rows(times, [(c, d.shape[1], lambda out, d=d: np.copyto(out, d)) for c, d in dense], sparse)
    writer.finish()
    block_cpu = cpu() - started
    started = cpu()
    reference = Writer(io.BytesIO(), chunk_size=CHUNK_BYTES, compression=CompressionType.ZSTD)
    reference.start("ros2", "qauv-fmi")
    for _ in range(channels):
        reference.register_channel("/", "cdr", 0)
    for times, dense, sparse in blocks:
        messages = [(c, times[k], d[k]) for c, d in dense for k in range(len(times))]
        messages += [(c, times[k], d[j]) for c, rows, d in sparse for j, k in enumerate(rows)]
        for channel, t, data in messages:
            reference.add_message(channel, int(t), data.tobytes(), int(t))
    reference.finish()
    mcap_cpu = cpu() - started
    print(f"3. {n} messages ({n / len(result.data):.2f} a row): numbers and CDR bytes {encode:.2f} s "
          f"({1e6 * encode / n:.2f} us a message); the block writer (records, zstd chunks, indexes, summary) "
          f"{block_cpu:.2f} s ({1e6 * block_cpu / n:.2f} us a message); together "
          f"{(encode + block_cpu) / sim_cpu:.1f} x the simulation's CPU; for comparison the mcap library's Writer, "
          f"one add_message a message, {mcap_cpu:.2f} s ({1e6 * mcap_cpu / n:.2f} us a message, "
          f"{mcap_cpu / sim_cpu:.1f} x the simulation)")
    return result


def report_animation(plan, result, repeat, folder):
    """4. of the module docstring."""
    vehicle = vehicle_geometry(plan)

    def drawn():
        wall, started = time.perf_counter(), cpu()
        animate(result, folder, vehicle, mp4=False)
        return time.perf_counter() - wall, cpu() - started

    wall, used = best(repeat, drawn)
    size = (folder / "animation.gif").stat().st_size
    frames = len(np.arange(0, result.time[-1] - result.time[0] + 1e-9, SPEED / FPS))
    print(f"4. animation at {SPEED:g} s/s, {FPS:g} fps, {SIZE[0]}x{SIZE[1]}: {frames} frames, {wall:.1f} s wall, "
          f"{used:.1f} s CPU (target <= 30 s), GIF {size / 1e6:.2f} MB (target <= 10 MB)")
    if find_spec("imageio_ffmpeg") is None:
        return

    def with_mp4():
        wall, started, children = time.perf_counter(), cpu(), child_cpu()
        animate(result, folder, vehicle)
        return time.perf_counter() - wall, cpu() - started, child_cpu() - children

    wall, used, ffmpeg = best(repeat, with_mp4)
    size = (folder / "animation.mp4").stat().st_size
    print(f"   with animation.mp4 too (imageio-ffmpeg): {wall:.1f} s wall, {used:.1f} s CPU here and {ffmpeg:.1f} s "
          f"in ffmpeg; MP4 {size / 1e6:.2f} MB")


if __name__ == "__main__":
    sys.exit(main())
