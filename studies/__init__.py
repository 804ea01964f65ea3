"""The paper's scenario and campaign, its validation, sweeps on Dask, robustness, reports and figures."""
