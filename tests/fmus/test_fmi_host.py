"""The test C host itself: every parameter type reaches the FMU, bad arguments are refused."""
import subprocess

import numpy as np
from fmi_host import host_binary, python_free_environment, run_c_host, run_fmpy
from fmpy import extract


def test_real_integer_and_boolean_parameters_reach_the_fmu_as_through_fmpy(controller_fmu, tmp_path_factory):
    unzipdir = extract(controller_fmu, unzipdir=tmp_path_factory.mktemp("host_controller"))
    inputs = {"x": 30.0, "y": -10.0, "psi": 0.1, "u": 0.2}
    outputs = ("F1", "F2", "F3", "F4", "xi_1")
    runs = {}
    for switches in ({"use_antiwindup": True, "controller_type": 1}, {"use_antiwindup": False, "controller_type": 2}):
        args = (unzipdir, 0.0, 0.01, 50, inputs, {"delta": -0.3, **switches}, outputs)
        c_run, py_run = run_c_host(host_binary(tmp_path_factory), *args), run_fmpy(*args)
        assert c_run.returncode == 0, c_run.log
        for name in outputs:
            assert np.array_equal(c_run.outputs[name], py_run.outputs[name]), (switches, name)
        runs[switches["use_antiwindup"]] = c_run
    assert not np.array_equal(runs[True].outputs["F1"], runs[False].outputs["F1"])


def test_bad_arguments_are_refused_with_a_usage_error(tmp_path_factory):
    host = str(host_binary(tmp_path_factory))
    for args in ([], ["lib.so", "guid", "file:///", "0", "0.01", "ten"], ["lib.so", "guid", "file:///", "0", "0.01",
                                                                          "1", "set:3=abc"]):
        result = subprocess.run([host, *args], capture_output=True, text=True, env=python_free_environment())
        assert result.returncode == 2, (args, result.stderr)
        assert result.stderr.strip(), args
