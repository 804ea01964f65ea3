"""The facts of a run (docs/system-files.md §run.json): read back from run.json and the reports' opening lines,
each checked against a second route (the file's own hash, its model description, git, the modules' versions)."""
import hashlib
import json
import socket
import subprocess
from datetime import datetime, timedelta, timezone
from pathlib import Path

import fmpy
import numpy
import pythonfmu
from fmpy import read_model_description

import qauv
from qauv.cli import main
from qauv.cosim.engine.provenance import invoked, markdown, provenance


def git_head():
    """(commit, dirty) of the checkout qauv is imported from, or None when it is an installed copy."""
    folder = Path(qauv.__file__).resolve().parent
    listed = subprocess.run(["git", "-C", folder, "ls-files", "__init__.py"], capture_output=True, text=True)
    if listed.returncode or not listed.stdout.strip():
        return None
    commit = subprocess.check_output(["git", "-C", folder, "rev-parse", "HEAD"], text=True).strip()
    diff = subprocess.run(["git", "-C", folder, "diff", "--quiet", "HEAD"]).returncode
    return {"commit": commit, "dirty": diff != 0}


def check_fmu(facts, path):
    md = read_model_description(str(path))
    assert facts == {"file": str(path), "sha256": hashlib.sha256(Path(path).read_bytes()).hexdigest(),
                     "guid": md.guid, "version": qauv.__version__}


def check_common(facts, before):
    started = datetime.fromisoformat(facts["started_utc"])
    assert started.utcoffset() == timedelta(0)
    assert before - timedelta(seconds=1) <= started <= datetime.now(timezone.utc)
    assert facts["host"] == socket.gethostname()
    assert facts["qauv_version"] == qauv.__version__
    assert facts["git"] == git_head()
    assert facts["python"].startswith("CPython ") and facts["python"].split()[1] in __import__("sys").version
    assert facts["packages"] == {"fmpy": fmpy.__version__, "numpy": numpy.__version__,
                                 "pythonfmu": pythonfmu.__version__}


def test_run_json_has_the_facts_of_the_run(workdir):
    before = datetime.now(timezone.utc)
    assert main(["run", "--stop-time", "0.05", "--out", "out"]) == 0
    info = json.loads((workdir / "out" / "run.json").read_text())
    check_common(info, before)
    assert info["command"] == "qauv run --stop-time 0.05 --out out"
    assert info["system"] == "the paper's closed loop"
    assert sorted(info["fmus"]) == ["controller", "plant"]
    for name, facts in info["fmus"].items():
        check_fmu(facts, info["instances"][name]["fmu"])
        assert info["instances"][name]["version"] == qauv.__version__


def test_a_report_opens_with_the_facts_and_says_when_it_is_a_quick_run(plant_fmu):
    with invoked("qauv robustness --quick", quick=True):
        quick = provenance({"plant": plant_fmu})
    assert quick["command"] == "qauv robustness --quick" and quick["quick"] is True
    full = provenance({"plant": plant_fmu}, command="qauv robustness")
    assert "quick" not in full, "outside a command the facts say nothing of --quick"
    lines = markdown(quick).splitlines()
    assert lines[0] == "> **A quick (smoke) run: its numbers are not the study's.**"
    text = markdown(full)
    assert "quick" not in text and "`qauv robustness`" in text and full["started_utc"] in text
    digest = hashlib.sha256(plant_fmu.read_bytes()).hexdigest()
    assert f"> plant: {plant_fmu}, version {qauv.__version__}, GUID {full['fmus']['plant']['guid']}, " \
           f"SHA-256 {digest}." in text.splitlines()
    assert text.endswith("\n\n") and all(line.startswith(">") for line in text.splitlines()[:-1])


def test_a_copy_in_no_git_work_tree_asks_no_git(tmp_path, monkeypatch):
    """An installed copy outside any checkout has no commit, found without starting git; inside a work tree git
    is asked."""
    from qauv.cosim.engine import provenance as module

    folder = tmp_path / "site-packages" / "qauv"
    folder.mkdir(parents=True)
    assert not any((p / ".git").exists() for p in (folder, *folder.parents))
    started, run = [], subprocess.run
    monkeypatch.setattr(module.subprocess, "run", lambda *a, **k: started.append(a[0]) or run(*a, **k))
    assert module.checkout.__wrapped__(folder) is None and started == []
    subprocess.run(["git", "init", "-q", str(tmp_path)], check=True)
    started.clear()
    assert module.checkout.__wrapped__(folder) is None  # site-packages/qauv is not tracked there
    assert started and started[0][:3] == ["git", "-C", str(folder)]
