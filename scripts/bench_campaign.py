#!/usr/bin/env python
"""Campaign throughput with 1 and 2 local Dask workers, the parallel efficiency and the
per-run overhead against bare simulate calls (split into the part outside the runs and
the runs' own time against bare), each also from pairs that take the machine's drift
out, and beside them the machine's own scaling of two bare processes and Dask's own cost
for a reference task of a run's length (diagrams.studies.campaign_bench, dask_reference),
as JSON.

    .venv/bin/python scripts/bench_campaign.py [--runs 32] [--duration 4]
        [--pairs 4] [--reference-pairs 4] [--out FILE]
"""

import argparse

from baxter_nash.diagrams.studies.campaign_bench import bench_campaign, require_arguments
from baxter_nash.diagrams.studies.pairs import flag
from baxter_nash.diagrams.run.outputs import write_json


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=32, help="runs per campaign (>= 2)")
    ap.add_argument("--duration", type=float, default=4.0, help="simulated s per run")
    ap.add_argument("--pairs", type=int, default=4,
                    help="pairs of campaigns against bare runs, and of one worker against two "
                         "(>= 2)")
    ap.add_argument("--reference-pairs", type=int, default=4,
                    help="pairs of Dask's reference task (plain Python; 0 skips it, else >= 2)")
    ap.add_argument("--out", default="outputs/bench_campaign.json", help="JSON file")
    args = ap.parse_args()
    try:
        require_arguments(args.runs, args.duration, args.pairs, args.reference_pairs,
                          name=flag)
    except ValueError as bad:
        ap.error(str(bad))
    result = bench_campaign(args.runs, args.duration, reference_pairs=args.reference_pairs,
                            pairs=args.pairs)
    write_json(result, args.out)


if __name__ == "__main__":
    main()
