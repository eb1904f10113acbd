"""Stability report of a scenario: baxter-nash stability, as a script."""

import sys

from baxter_nash.diagrams.cli import main

if __name__ == "__main__":
    sys.exit(main(["stability", *sys.argv[1:]]))
