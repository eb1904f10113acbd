#!/usr/bin/env python
"""The robot interface in wall-clock time: robot and drive as two processes over LCM in
a private network namespace, at each rate, with and without a busy process; loop timing,
message age and the true tracking beside the in-process twin's
(diagrams.studies.realtime_bench), as JSON. Needs root (unshare -n).

    .venv/bin/python scripts/bench_realtime.py [--rates 1000 500] [--duration 24] [--out FILE]
"""

import argparse

from baxter_nash.diagrams.run.outputs import write_json
from baxter_nash.diagrams.studies.realtime_bench import bench_realtime


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="scenarios/realtime.yaml", help="scenario YAML")
    ap.add_argument("--rates", type=float, nargs="+", default=[1000.0, 500.0],
                    help="control and sensor rates, Hz")
    ap.add_argument("--duration", type=float, default=24.0, help="the task's s per run")
    ap.add_argument("--no-busy", action="store_true", help="skip the busy-process runs")
    ap.add_argument("--out", default="outputs/bench_realtime.json", help="JSON file")
    args = ap.parse_args()
    for r in args.rates:
        if not 10.0 <= r <= 5000.0:
            ap.error(f"--rates: {r:g} is invalid; give rates in [10, 5000] Hz")
    if not args.duration > 0:
        ap.error(f"--duration: {args.duration} is invalid; give a positive time")
    write_json(bench_realtime(args.config, args.rates, args.duration,
                              (False,) if args.no_busy else (False, True)), args.out)


if __name__ == "__main__":
    main()
