"""Identification on seeded twin logs: recovered levels against the twin's true ones and
the 95 % intervals' coverage, as JSON (README, Calibration).

    python scripts/identification_accuracy.py [--seeds 20] [--length 60] [--out FILE]
"""

import argparse
import json
import warnings
from pathlib import Path

from baxter_nash.diagrams.identification.accuracy import one_seed, reproduction, summary
from baxter_nash.diagrams.scenario import load_scenario


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="scenarios/baxter_twin.yaml")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--length", type=float, default=60.0)
    ap.add_argument("--out", default="outputs/identification_accuracy.json")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    scenario = load_scenario(args.config)
    reports, identified = [], None
    for seed in range(1, args.seeds + 1):
        report, hardware = one_seed(scenario, seed, args.length)
        reports.append(report)
        identified = identified or hardware
        print(f"seed {seed}: Coulomb {[round(c, 4) for c in reports[-1]['coulomb_friction_nm']]}",
              flush=True)
    true, found = reproduction(scenario, identified)
    result = dict(summary(scenario, reports), reproduction=dict(
        note="the scenario's twin run against the same with seed 1's identified hardware",
        true=true, identified=found), reports=reports)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(result, f, indent=1)
    print(json.dumps({k: v for k, v in result.items() if k != "reports"}, indent=1))


if __name__ == "__main__":
    main()
