"""Studies (what scripts/ and `compare` run): `compare` and its figures, `twin_effects`,
`performance`, `campaign_bench`."""
