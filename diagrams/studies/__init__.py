"""Studies (what scripts/ and `compare` run): `compare` and its figures, `twin_effects`,
`performance` with the contact main job's reference (`contact_reference`),
`campaign_bench` with Dask's own cost for a reference task beside it (`dask_reference`)
and the drift-free pairs both use (`pairs`)."""
