"""Campaigns: the plan of runs (`plan`), their Dask run (`run`) in tasks (`tasks`), the
Parquet store (`store`) and the summary (`summary`)."""
