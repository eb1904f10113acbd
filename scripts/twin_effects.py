"""The twin's effects alone and together, and its sensitivity to each assumed level.

Usage: python scripts/twin_effects.py [--config scenarios/baxter_twin.yaml]
       [--out twin_effects.json] [--no-sensitivity] [--prototype]
Prints two Markdown tables (the README's) and writes them as JSON; --prototype instead
prints issue 10's prototype cases measured on the twin.
"""

import argparse
import json
import sys

from baxter_nash.diagrams import load_scenario
from baxter_nash.diagrams.studies import twin_effects as te


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="scenarios/baxter_twin.yaml", help="the twin's scenario")
    ap.add_argument("--out", default="twin_effects.json", help="JSON file to write")
    ap.add_argument("--no-sensitivity", action="store_true", help="only the effects table")
    ap.add_argument("--prototype", action="store_true", help="only issue 10's prototype cases")
    args = ap.parse_args(argv)
    twin = load_scenario(args.config)
    if args.prototype:
        rows = [te.prototype_row(k, v) for k, v in te.prototype_scenarios(twin).items()]
        print(te.prototype_markdown(rows))
        return 0
    show = lambda row: print(f"  {row['case']}: RMS {row['rms_max_rad']:.2e} rad", flush=True)  # noqa: E731
    effects = te.table(te.effect_scenarios(twin), show)
    result = {"effects": effects}
    print(te.markdown(effects))
    if not args.no_sensitivity:
        result["sensitivity"] = te.table(te.sensitivity_scenarios(twin), show)
        print(te.markdown(result["sensitivity"]))
    with open(args.out, "w") as f:
        json.dump(result, f, indent=2)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    sys.exit(main())
