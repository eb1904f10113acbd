#!/usr/bin/env python
"""The project's loops against an all-C++ Drake loop (diagrams.studies.performance): interleaved
repetitions, the ratios, the controller step, the build and the start-up time, as JSON.

    .venv/bin/python scripts/bench_simulation.py [--repetitions 5] [--out FILE]
"""

import argparse
import warnings

from baxter_nash.analysis import IndefiniteWeightWarning
from baxter_nash.diagrams import load_scenario
from baxter_nash.diagrams.controllers import Nash
from baxter_nash.diagrams.run.outputs import write_json
from baxter_nash.diagrams.studies.performance import benchmark
from baxter_nash.diagrams.scenario import Scenario


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repetitions", type=int, default=5, help="interleaved rounds (>= 1)")
    ap.add_argument("--twin", default="scenarios/baxter_twin.yaml", help="the twin scenario")
    ap.add_argument("--out", default="outputs/bench_simulation.json", help="JSON file")
    args = ap.parse_args()
    if args.repetitions < 1:
        ap.error(f"--repetitions: {args.repetitions} is invalid; give at least 1")
    warnings.simplefilter("ignore", IndefiniteWeightWarning)
    ideal = Scenario(controller=Nash(preset="paper"))
    result = benchmark(ideal, load_scenario(args.twin), args.repetitions)
    write_json(result, args.out)


if __name__ == "__main__":
    main()
