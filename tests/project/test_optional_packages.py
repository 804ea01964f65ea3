"""`pip install .` installs no extra: everything but the ROS 2 recording's writer runs without the optional packages.

Each test runs a fresh interpreter in which the optional packages (the `ros2` extra and the test extra's own) cannot
be imported, as on a machine that installed qauv-fmi alone."""
import shutil
import subprocess
import sys

from test_import_graph import MODULES

#: The top-level modules of the optional packages: the ros2 extra (mcap, mcap-ros2-support, zstandard), and what
#: only the tests, the docs or optional features install.
OPTIONAL = ("mcap", "mcap_ros2", "zstandard", "rosbags", "imageio_ffmpeg", "libcosimpy", "filterpy", "hypothesis")
#: What makes them unimportable, before anything else is imported.
BLOCK = f"""
import importlib.abc, sys
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] in {OPTIONAL!r}:
            raise ModuleNotFoundError(f"No module named {{name!r}} (blocked: an optional package)", name=name)
sys.meta_path.insert(0, Block())
"""
#: The modules that need the ros2 extra: the MCAP writer process's own (docs/ros2.md).
NEEDS_ROS2 = {"qauv.studies.ros2.blocks", "qauv.studies.ros2.encoding", "qauv.studies.ros2.writer"}


def test_the_block_holds():
    code = BLOCK + "import mcap\n"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 1 and "blocked: an optional package" in done.stderr


def test_only_the_mcap_writer_needs_an_optional_package():
    names = sorted(name for name in MODULES if not name.startswith("qauv.fmus.slaves."))  # the slaves: in FMUs
    code = BLOCK + f"""
import importlib
for name in {names!r}:
    try:
        importlib.import_module(name)
    except ModuleNotFoundError as error:
        print(name, error.name)
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    failed = dict(line.split() for line in done.stdout.splitlines())
    assert set(failed) == NEEDS_ROS2, failed
    assert set(failed.values()) <= {"mcap", "mcap_ros2", "zstandard"}


def test_qauv_run_runs_without_the_optional_packages(tmp_path, plant_fmu, controller_fmu):
    (tmp_path / "fmus").mkdir()
    for fmu in (plant_fmu, controller_fmu):
        shutil.copy(fmu, tmp_path / "fmus")
    code = BLOCK + "from qauv.cli import main\nsys.exit(main(sys.argv[1:]))\n"
    done = subprocess.run([sys.executable, "-c", code, "run", "--stop-time", "2", "--fmu-dir", "fmus",
                           "--out", "run"], capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "steady-state error" in done.stdout
    assert (tmp_path / "run" / "result.csv").is_file() and (tmp_path / "run" / "path.png").is_file()
