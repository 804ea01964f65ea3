"""One case of a sweep, run in a process of its own: the system, then its metrics.

`python -m qauv.cosim.studies.case_run DIR` reads a pickled (System, t_steady)
on stdin, runs the system into DIR/result.csv and writes DIR/outcome.json:
{"status": "ok" or the one-line error, and the metrics when ok}. Each case gets
a fresh process because pythonfmu 0.7.0's wrapper corrupts the interpreter's
state after a dozen FMU instances in one process, and so that a crash ends the
case, not the worker.
"""
import json
import pickle
import signal
import subprocess
import sys
from pathlib import Path

OUTCOME = "outcome.json"


def run_case(system, out, t_steady):
    """Run `system` into out/result.csv; {"status": ..., metrics} (metrics only when it ran to the end)."""
    from qauv.cosim.engine.master import Master
    from qauv.cosim.engine.plan import make_plan
    from qauv.cosim.engine.results import read_result
    from qauv.cosim.studies.metrics import case_metrics
    from qauv.cosim.studies.scenario import thrust_limits

    try:
        plan = make_plan(system)
        Master(plan).run(Path(out) / "result.csv")
        F_min, F_max = thrust_limits(plan)
        return {"status": "ok", **case_metrics(read_result(Path(out) / "result.csv"), t_steady, F_min, F_max)}
    except Exception as error:  # a case's failure of any kind is its row, not the end of the sweep
        return {"status": one_line(error)}


def run_case_process(system, out, t_steady):
    """run_case in a child process (this module's main); a child that dies is reported in the status."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    child = subprocess.run([sys.executable, "-m", __name__, str(out)], input=pickle.dumps((system, t_steady)),
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        return json.loads((out / OUTCOME).read_text())
    except (OSError, ValueError):
        code = child.returncode
        how = f"signal {signal.Signals(-code).name}" if code < 0 else f"exit code {code}"
        last = child.stderr.decode(errors="replace").strip().splitlines()[-1:] or ["no message"]
        return {"status": f"the case's process ended with {how}: {last[0]}"}


def one_line(error):
    """The message of `error` on one line; its type first unless it is one of the project's errors (exit_code)."""
    text = " ".join(str(error).split())
    return text if hasattr(error, "exit_code") else f"{type(error).__name__}: {text}"


def main(out):
    system, t_steady = pickle.load(sys.stdin.buffer)
    outcome = run_case(system, out, t_steady)
    (Path(out) / OUTCOME).write_text(json.dumps(outcome))


if __name__ == "__main__":
    main(sys.argv[1])
