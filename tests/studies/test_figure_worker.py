"""`qauv run`'s figures drawn by a child process started before the run (qauv.studies.figures.worker): the same
pixels as drawn in the command's own process, a failed child leaving the figures to the command, a missing column
named, a child handed no job ended with the command, Ctrl-C ending the command and its child."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from qauv.cli import main
from qauv.cosim.engine.master import CHUNK
from qauv.cosim.engine.results import Result, read_result
from qauv.studies.figures import plots
from qauv.studies.figures.plots import run_figures
from qauv.studies.figures.worker import FigureWorker
from qauv.studies.run.report import FIGURES, report

LIMITS = (-40.0, 40.0)


@pytest.fixture(scope="module")
def short_run(tmp_path_factory, user_cache, plant_fmu, controller_fmu):
    """A 5-s run of the paper's closed loop (`qauv run`): its folder, figures drawn by the worker."""
    out = tmp_path_factory.mktemp("run")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("XDG_CACHE_HOME", str(user_cache))
        patch.setenv("QAUV_FMU_DIR", str(plant_fmu.parent))
        assert main(["run", "--stop-time", "5", "--out", str(out)]) == 0
    return out


def pixels(path):
    return np.asarray(Image.open(path).convert("RGBA"))


def test_the_worker_draws_the_pixels_this_process_draws(short_run, tmp_path):
    result = read_result(short_run / "result.csv")
    (tmp_path / "worker").mkdir()
    by_worker = FigureWorker().figures(result, tmp_path / "worker", LIMITS)
    here = run_figures(result, tmp_path, LIMITS)
    assert by_worker is not None, "the worker drew nothing (its error is on stderr)"
    assert [p.name for p in by_worker] == [p.name for p in here] == list(FIGURES[:5])
    for a, b in zip(by_worker, here):
        assert np.array_equal(pixels(a), pixels(b)), f"{a.name} differs between the two processes"


def drawn_where(monkeypatch, log, fails_in_the_fork=False):
    """Wrap every figure of run_figures so that each draw appends `NAME PID` to the file `log` (and, with
    fails_in_the_fork, raises in any process but this one before drawing)."""
    parent = os.getpid()

    def wrapped(figure):
        def draw(runs, path, *args):
            with open(log, "a") as f:
                f.write(f"{path.name} {os.getpid()}\n")
            if fails_in_the_fork and os.getpid() != parent:
                raise RuntimeError("drawn in the fork")
            time.sleep(0.05)  # the fork is under way before this process could take every figure
            return figure(runs, path, *args)
        return draw

    for name in ("path", "errors", "attitude", "velocities", "thrusts"):
        monkeypatch.setattr(plots, f"{name}_figure", wrapped(getattr(plots, f"{name}_figure")))


def test_the_two_processes_share_the_figures_each_drawn_once(short_run, tmp_path, monkeypatch):
    """This process and its fork take the figures from one queue: each figure drawn once, by one of the two."""
    drawn_where(monkeypatch, tmp_path / "log")
    paths = run_figures(read_result(short_run / "result.csv"), tmp_path, LIMITS)
    lines = [line.split() for line in (tmp_path / "log").read_text().splitlines()]
    assert sorted(name for name, _ in lines) == sorted(FIGURES[:5]) == sorted(p.name for p in paths)
    assert len({pid for _, pid in lines}) == 2, "one process drew every figure"
    for name in FIGURES[:5]:
        assert np.array_equal(pixels(tmp_path / name), pixels(short_run / name)), name


def test_a_fork_that_fails_leaves_its_figures_to_this_process(short_run, tmp_path, monkeypatch):
    """Every figure fails in the fork: this process draws those it did not take itself, the same pixels."""
    drawn_where(monkeypatch, tmp_path / "log", fails_in_the_fork=True)
    paths = run_figures(read_result(short_run / "result.csv"), tmp_path, LIMITS)
    assert [p.name for p in paths] == list(FIGURES[:5])
    by_parent = [name for name, pid in (line.split() for line in (tmp_path / "log").read_text().splitlines())
                 if int(pid) == os.getpid()]
    assert sorted(by_parent) == sorted(FIGURES[:5])  # the fork's one figure again, and the rest
    for name in FIGURES[:5]:
        assert np.array_equal(pixels(tmp_path / name), pixels(short_run / name)), name


def test_a_refused_fork_leaves_every_figure_to_this_process(short_run, tmp_path, monkeypatch):
    def refused():
        raise BlockingIOError(11, "Resource temporarily unavailable")

    monkeypatch.setattr(os, "fork", refused)
    drawn_where(monkeypatch, tmp_path / "log")
    run_figures(read_result(short_run / "result.csv"), tmp_path, LIMITS)
    assert {line.split()[1] for line in (tmp_path / "log").read_text().splitlines()} == {str(os.getpid())}
    assert {p.name for p in tmp_path.glob("*.png")} == set(FIGURES[:5])


def test_the_worker_draws_without_the_cyclic_garbage_collector(tmp_path, monkeypatch):
    """The child unpickles its job with the collector off: a job whose unpickling writes gc.isenabled() down."""
    (tmp_path / "gc_probe.py").write_text(
        "import gc\n"
        "def record(path):\n"
        "    open(path, 'w').write(str(gc.isenabled()))\n"
        "class Probe:\n"
        "    def __init__(self, path): self.path = path\n"
        "    def __reduce__(self): return (record, (self.path,))\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]))
    import gc_probe

    assert FigureWorker().figures(gc_probe.Probe(str(tmp_path / "enabled")), tmp_path, LIMITS) is None  # no figure
    assert (tmp_path / "enabled").read_text() == "False"


def test_a_worker_that_died_leaves_the_figures_to_the_caller(short_run, tmp_path):
    worker = FigureWorker()
    worker.process.kill()
    worker.process.wait()
    assert worker.figures(read_result(short_run / "result.csv"), tmp_path, LIMITS) is None
    assert not list(tmp_path.glob("*.png"))


def test_a_run_whose_worker_died_still_gets_its_figures(short_run, tmp_path, plant_fmu, monkeypatch, capsys):
    """report() with a dead worker draws in this process: the same figures."""
    from qauv.cosim.commands.running import planned
    from qauv.cosim.engine.master import Master
    from qauv.studies.run.default_system import PAPER

    monkeypatch.setenv("QAUV_FMU_DIR", str(plant_fmu.parent))
    plan = planned(None, PAPER, change=lambda system: setattr(system, "stop_time", 5.0))
    outcome = Master(plan).run(tmp_path / "result.csv", keep=True)
    worker = FigureWorker()
    worker.process.kill()
    report(plan, outcome, tmp_path, worker=worker)
    assert {p.name for p in tmp_path.glob("*.png")} == set(FIGURES[:5])
    for name in FIGURES[:5]:
        assert np.array_equal(pixels(tmp_path / name), pixels(short_run / name)), name
    assert "max |e_x|" in capsys.readouterr().out


def test_a_missing_column_is_named_by_the_worker(short_run, tmp_path):
    result = read_result(short_run / "result.csv")
    keep = [i for i, name in enumerate(result.names) if name != "plant.psi"]
    without_yaw = Result([result.names[i] for i in keep], [result.units[i] for i in keep], result.data[:, keep])
    with pytest.raises(KeyError, match="plant.psi"):
        FigureWorker().figures(without_yaw, tmp_path, LIMITS)


def test_a_worker_handed_no_job_ends_with_the_command():
    worker = FigureWorker()
    worker.close()
    assert worker.process.returncode is not None and worker.process.stdout.closed


def workers_of(pid):
    """The pids of the figure workers that process `pid` started, itself or through its children (the command
    runs `run` in a child process of its own), from /proc."""
    parents, commands = {}, {}
    for entry in Path("/proc").iterdir():
        try:
            commands[int(entry.name)] = (entry / "cmdline").read_bytes()
            parents[int(entry.name)] = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue
    family, grew = {pid}, True
    while grew:
        grown = family | {child for child, parent in parents.items() if parent in family}
        family, grew = grown, grown != family
    return [p for p in family - {pid} if b"figures/worker.py" in commands.get(p, b"")]


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads the process table from /proc")
def test_ctrl_c_ends_the_run_and_its_worker_in_one_line(tmp_path, plant_fmu, controller_fmu):
    """SIGINT to the command's process group, as Ctrl-C sends it: exit code 130, one line, no worker left, and the
    rows up to there kept (the master stops between two chunks of steps, not inside an FMU's call)."""
    env = {**os.environ, "QAUV_FMU_DIR": str(plant_fmu.parent)}
    run = subprocess.Popen([sys.executable, "-m", "qauv.cli", "run", "--stop-time", "6000", "--out", str(tmp_path)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, start_new_session=True)
    deadline = time.monotonic() + 120
    while not ((tmp_path / "result.csv").exists() and (tmp_path / "result.csv").stat().st_size > 10_000):
        assert run.poll() is None and time.monotonic() < deadline, "the run did not get under way"
        time.sleep(0.05)
    workers = workers_of(run.pid)
    assert len(workers) == 1, "the figure worker runs beside the simulation"
    written = (tmp_path / "result.csv").read_text().count("\n") - 1  # rows on disk when the signal goes
    os.killpg(run.pid, signal.SIGINT)
    out, err = run.communicate(timeout=60)
    assert run.returncode == 130 and err.strip().splitlines() == ["qauv run: interrupted"], err
    assert not Path(f"/proc/{workers[0]}").exists(), "the figure worker outlived the command"
    rows = read_result(tmp_path / "result.csv").time
    chunk = CHUNK * 0.01  # s: the run stops at the end of a chunk of steps
    assert len(rows) >= written and rows[-1] < 6000 and np.allclose(np.diff(rows), 0.01)
    assert np.isclose(rows[-1] / chunk, round(rows[-1] / chunk)), f"stopped at t = {rows[-1]} s, inside a chunk"
    assert json.loads((tmp_path / "run.json").read_text())["ended"] == "interrupted (SIGINT)"


def test_the_worker_starts_for_the_papers_system_and_for_a_system_file_only_with_our_plant(
        tmp_path, user_cache, plant_fmu, controller_fmu, monkeypatch, capsys):
    from qauv.studies.run import outputs

    started, start = [], outputs._worker
    monkeypatch.setattr(outputs, "_worker", lambda: started.append(1) or start())
    monkeypatch.setenv("XDG_CACHE_HOME", str(user_cache))
    monkeypatch.setenv("QAUV_FMU_DIR", str(plant_fmu.parent))
    for name, expected in (("plant", 1), ("vehicle", 0)):  # "vehicle": no instance plant, no figure to draw
        path = tmp_path / f"{name}.toml"
        path.write_text(f'stop_time = 0.1\nstep = 0.01\n[components.{name}]\nfmu = "{plant_fmu}"\n')
        started.clear()
        assert main(["run", str(path), "--out", str(tmp_path / name)]) == 0
        assert len(started) == expected, name
        assert (tmp_path / name / "velocities.png").exists() == bool(expected)
    started.clear()
    assert main(["run", "--stop-time", "0.1", "--out", str(tmp_path / "paper")]) == 0
    assert len(started) == 1
