"""Studies (what scripts/ and `compare` run): `compare` and its figures, `twin_effects`,
`performance`, `campaign_bench` with Dask's own floor beside it (`dask_floor`) and the
drift-free pairs both use (`pairs`)."""
