#!/usr/bin/env bash
# Set up the virtual environment (idempotent) and run the main job: the pick-and-place
# with contact (scenarios/pick_and_place.yaml) and all its outputs (see README).
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/python -m pip install -q --disable-pip-version-check -e '.[campaign]'
exec .venv/bin/baxter-nash run --config scenarios/pick_and_place.yaml --overwrite "$@"
