#!/usr/bin/env bash
# Set up the virtual environment (installing only when pyproject.toml changed) and run the
# main job: the pick-and-place with contact (scenarios/pick_and_place.yaml), written to
# outputs/pick_and_place/ (see README; --overwrite keeps any file of yours in it). The
# arms extra brings the other arms and Rethink's meshes, which the replay draws Baxter with.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup_venv.sh campaign,arms
exec .venv/bin/baxter-nash run --config scenarios/pick_and_place.yaml --overwrite "$@"
