"""Campaigns: the plan of runs (`plan`), their Dask run (`run`), the Parquet store
(`store`) and the summary (`summary`)."""
