"""Campaigns: sweep specs, their cases, the Dask cluster, case processes and the cases table."""
