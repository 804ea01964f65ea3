"""Shared fixtures: the FMUs are built once per test run from the sources in this tree, in folders that the
pytest-xdist workers share (each FMU built by the first worker to ask, under a file lock); the user cache
(qauv.fmus.packaging.cache) is a folder of each worker's session, never the user's; the stop signals are at their
defaults in every test."""
import os
import shutil
import signal

import pytest
from filelock import FileLock
from fmpy import extract

from qauv.fmus.packaging.build import build_fmu


@pytest.fixture(scope="session", autouse=True)
def stop_signals_at_their_defaults():
    """SIGINT, SIGTERM and SIGHUP at their defaults in the test process and the processes it starts, as in a
    terminal: a session started in the background of a non-interactive shell ignores SIGINT (POSIX), one under
    nohup SIGHUP, and `qauv`, as CPython does, keeps a signal it was started ignoring, so that the tests that
    stop runs with signals would test nothing."""
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGHUP, signal.SIG_DFL)
    yield
    for signum, handler in previous.items():
        signal.signal(signum, handler)


def _shared_folder(tmp_path_factory, name):
    """A folder of this test run that every xdist worker sees (the workers' common base), made if missing."""
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent
    folder = root / name
    folder.mkdir(exist_ok=True)
    return folder


def _built(name, folder, **options):
    """folder/<name>.fmu, built by the first worker that asks for it while the others wait on the folder's lock."""
    fmu = folder / f"{name}.fmu"
    with FileLock(folder / f".{name}.lock"):
        if not fmu.exists():
            build_fmu(name, folder, **options)
    return fmu


@pytest.fixture(scope="session")
def user_cache(tmp_path_factory):
    """The session's XDG_CACHE_HOME."""
    return tmp_path_factory.mktemp("cache")


@pytest.fixture(autouse=True)
def _user_cache(user_cache, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(user_cache))
    monkeypatch.delenv("QAUV_FMU_DIR", raising=False)


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    return _shared_folder(tmp_path_factory, "fmus")


@pytest.fixture(scope="session")
def plant_fmu(fmu_dir):
    """Path of a freshly built QAUVPlant.fmu."""
    return _built("QAUVPlant", fmu_dir)


@pytest.fixture(scope="session")
def lag_plant_fmu(fmu_dir):
    """Path of a freshly built QAUVPlantLag.fmu (the thruster lag among its Model Exchange states)."""
    return _built("QAUVPlantLag", fmu_dir)


@pytest.fixture(scope="session")
def controller_fmu(fmu_dir):
    """Path of a freshly built QAUVController.fmu."""
    return _built("QAUVController", fmu_dir)


@pytest.fixture(scope="session")
def baseline_fmu(fmu_dir):
    """Path of a freshly built QAUVBaseline.fmu."""
    return _built("QAUVBaseline", fmu_dir)


@pytest.fixture(scope="session")
def plant_dir(plant_fmu, tmp_path_factory):
    """The built QAUVPlant.fmu, extracted."""
    return extract(plant_fmu, unzipdir=tmp_path_factory.mktemp("plant"))


@pytest.fixture(scope="session")
def controller_dir(controller_fmu, tmp_path_factory):
    """The built QAUVController.fmu, extracted."""
    return extract(controller_fmu, unzipdir=tmp_path_factory.mktemp("controller"))


@pytest.fixture(scope="session")
def ocean_fmu(fmu_dir):
    """Path of a freshly built OceanCurrent.fmu."""
    return _built("OceanCurrent", fmu_dir)


@pytest.fixture(scope="session")
def ocean_dir(ocean_fmu, tmp_path_factory):
    """The built OceanCurrent.fmu, extracted."""
    return extract(ocean_fmu, unzipdir=tmp_path_factory.mktemp("ocean"))


@pytest.fixture
def workdir(tmp_path, monkeypatch, plant_fmu, controller_fmu, ocean_fmu):
    """A working directory whose fmus/ holds the three freshly built FMUs (newer than their sources), named as the
    FMU folder by QAUV_FMU_DIR (relative: fmus)."""
    monkeypatch.setenv("QAUV_FMU_DIR", "fmus")
    (tmp_path / "fmus").mkdir()
    for fmu in (plant_fmu, controller_fmu, ocean_fmu):
        shutil.copy(fmu, tmp_path / "fmus")
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.fixture(scope="session")
def fmi3_dir(tmp_path_factory, plant_fmu, controller_fmu, ocean_fmu):
    """A folder with QAUVPlant.fmu, QAUVController.fmu and OceanCurrent.fmu built as FMI 3.0 FMUs (docs/fmi3.md),
    after the FMI 2.0 ones (whose compiled model code they reuse)."""
    folder = _shared_folder(tmp_path_factory, "fmus3")
    for name in ("QAUVPlant", "QAUVController", "OceanCurrent"):
        _built(name, folder, fmi_version=3)
    return folder


@pytest.fixture(scope="session")
def standalone_fmu_dir(tmp_path_factory):
    """The folder of the session's standalone FMUs (docs/standalone.md), each built on first use."""
    return _shared_folder(tmp_path_factory, "standalone")


def _standalone(name, folder, tmp_path_factory):
    fmu = _built(name, folder, standalone=True)
    return extract(fmu, unzipdir=tmp_path_factory.mktemp(f"standalone_{name}"))


def _standalone_dir(name):
    """A session fixture: `name`.fmu built with `standalone=True`, extracted."""
    @pytest.fixture(scope="session")
    def extracted(standalone_fmu_dir, tmp_path_factory):
        return _standalone(name, standalone_fmu_dir, tmp_path_factory)

    extracted.__doc__ = f"{name}.fmu built with `standalone=True`, extracted."
    return extracted


standalone_plant_dir = _standalone_dir("QAUVPlant")
standalone_controller_dir = _standalone_dir("QAUVController")
standalone_ocean_dir = _standalone_dir("OceanCurrent")
standalone_sensors_dir = _standalone_dir("QAUVSensors")
standalone_navigation_dir = _standalone_dir("QAUVNavigation")


@pytest.fixture(scope="session")
def sensors_fmu(fmu_dir):
    """Path of a freshly built QAUVSensors.fmu."""
    return _built("QAUVSensors", fmu_dir)


@pytest.fixture(scope="session")
def sensors_dir(sensors_fmu, tmp_path_factory):
    """The built QAUVSensors.fmu, extracted."""
    return extract(sensors_fmu, unzipdir=tmp_path_factory.mktemp("sensors"))


@pytest.fixture(scope="session")
def navigation_fmu(fmu_dir):
    """Path of a freshly built QAUVNavigation.fmu."""
    return _built("QAUVNavigation", fmu_dir)


@pytest.fixture(scope="session")
def navigation_dir(navigation_fmu, tmp_path_factory):
    """The built QAUVNavigation.fmu, extracted."""
    return extract(navigation_fmu, unzipdir=tmp_path_factory.mktemp("navigation"))
