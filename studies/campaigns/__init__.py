"""Campaigns: sweep specs, their cases, the Dask cluster, case processes and the cases table."""

#: Seconds a campaign waits for a first worker, by default (`--wait-workers`); here, light, for the commands'
#: arguments (qauv.studies.campaigns.cluster loads distributed).
WAIT_WORKERS = 60.0
