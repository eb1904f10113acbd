#!/usr/bin/env python
"""Every performance figure and target of the project as one JSON (diagrams.studies.performance):
the loops against the simplest all-C++ Drake loop of the same law (interleaved, one process;
`run` on the default scenario, and beside it the paper's preset),
the Nash solve against Drake's LQR (also with both cores busy), the contact main job (beside
its all-C++ reference of the same physics, in pairs), a campaign's overhead and parallel
efficiency at runs of 2, 4 and 8 simulated s (the worst counts); the reference loops'
code is in that module and in contact_reference. The targets take each figure with the
machine's drift taken out (paired); a target measured in pairs also gives each figure's
median interval, its confidence, and whether the intervals settle the verdict ("settled";
more pairs, `--campaign-pairs`, narrow the campaign's); the minimums' and brackets' figures
are beside them ("targets_unpaired"). It writes the JSON, then prints a line a target, one
for the contact main job against its reference and the malloc it ran on. Through
scripts/fast_malloc.sh (tcmalloc, as scripts/run.sh runs the main job):

    bash scripts/fast_malloc.sh .venv/bin/python scripts/bench_simulation.py
        [--repetitions 5] [--campaign-runs 16] [--campaign-pairs 4] [--no-contact] [--out FILE]
"""

import argparse
import warnings

from baxter_nash.analysis import IndefiniteWeightWarning
from baxter_nash.diagrams import load_scenario
from baxter_nash.diagrams.controllers import Nash
from baxter_nash.diagrams.run.outputs import write_json
from baxter_nash.diagrams.studies.performance import (benchmark, require_arguments,
                                                      verdict_lines)
from baxter_nash.diagrams.studies.contact_reference import reference_line
from baxter_nash.diagrams.studies.pairs import flag
from baxter_nash.diagrams.scenario import Scenario


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repetitions", type=int, default=5, help="interleaved rounds (>= 1)")
    ap.add_argument("--twin", default="scenarios/baxter_twin.yaml", help="the twin scenario")
    ap.add_argument("--campaign-runs", type=int, default=16,
                    help="runs of the campaign measured (>= 2; 0 skips it)")
    ap.add_argument("--campaign-pairs", type=int, default=4,
                    help="the campaign's pairs at each run length (>= 2)")
    ap.add_argument("--no-contact", action="store_true", help="skip the contact main job")
    ap.add_argument("--out", default="outputs/bench_simulation.json", help="JSON file")
    args = ap.parse_args()
    try:
        require_arguments(args.repetitions, args.campaign_runs, args.campaign_pairs,
                          name=flag)
    except ValueError as bad:
        ap.error(str(bad))
    warnings.simplefilter("ignore", IndefiniteWeightWarning)
    result = benchmark(Scenario(), load_scenario(args.twin), args.repetitions,
                       contact=not args.no_contact, campaign_runs=args.campaign_runs,
                       beside=Scenario(controller=Nash(preset="paper")),
                       campaign_pairs=args.campaign_pairs)
    write_json(result, args.out)
    print("\n".join(verdict_lines(result["targets"])))
    if result["contact_main_job"]:
        print(reference_line(result["contact_main_job"]))
    print(f"malloc: {result['malloc']} (scripts/fast_malloc.sh preloads tcmalloc)")


if __name__ == "__main__":
    main()
