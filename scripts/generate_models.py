"""Regenerate models/*.urdf|sdf from models/baxter_left_arm.toml."""

import argparse

from baxter_nash.models.generate import TABLE, write_models


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--table", default=str(TABLE), help="arm parameter table (TOML)")
    args = ap.parse_args(argv)
    for path in write_models(args.table):
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
