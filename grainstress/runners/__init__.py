"""Runners: batched ensembles on one machine (and, later, across many through Dask)."""
