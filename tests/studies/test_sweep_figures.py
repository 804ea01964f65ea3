"""The sweep figures: axes in the units the FMUs declare, histogram counts on whole numbers."""
from fmpy import read_model_description

from qauv.studies.campaigns.sweep_figures import metrics_figure, parameter_labels
from qauv.studies.campaigns.sweep_spec import loads_spec
from qauv.studies.metrics import METRICS

SPEC = """stop_time = 1.0
t_steady = 0.5
[system]
ocean = true
[grid]
"plant.F_max" = [30.0, 40.0]
"ocean.V_c_mean" = [0.0, 0.1]
"controller.controller_type" = [1, 3]
"""


def test_swept_parameters_carry_the_unit_of_their_model_description(workdir):
    names = ["plant.F_max", "ocean.V_c_mean", "controller.controller_type"]
    labels = parameter_labels(loads_spec(SPEC, "spec"), names)
    declared = {}
    for name in names:
        instance, _, variable = name.partition(".")
        fmu = {"plant": "QAUVPlant", "ocean": "OceanCurrent", "controller": "QAUVController"}[instance]
        md = read_model_description(str(workdir / "fmus" / f"{fmu}.fmu"))
        declared[name] = next(v.unit for v in md.modelVariables if v.name == variable)
    assert declared == {"plant.F_max": "N", "ocean.V_c_mean": "m/s", "controller.controller_type": None}
    assert labels == {"plant.F_max": "plant.F_max (N)", "ocean.V_c_mean": "ocean.V_c_mean (m/s)",
                      "controller.controller_type": "controller.controller_type"}


def test_histogram_counts_are_whole_numbers():
    """Three cases in 20 bins: a count axis of at most 2, which matplotlib would tick in quarters."""
    fig = metrics_figure("3 cases", lambda ax, metric: ax.hist([0.1, 0.2, 0.2], bins=20), None)
    axes = fig.get_axes()
    assert len(axes) == len(METRICS)
    for ax in axes:
        ticks = [t for t in ax.get_yticks() if ax.get_ylim()[0] <= t <= ax.get_ylim()[1]]
        assert ticks and all(float(t).is_integer() for t in ticks), (ax.get_xlabel(), ticks)
        assert ax.get_ylabel() == "cases"
