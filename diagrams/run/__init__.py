"""Running a loop: `simulate` (with the limits monitor), `metrics`, `figures`,
`departures`, `outputs` and their staging (`output_dir`)."""
