#!/usr/bin/env bash
# Set up the virtual environment (installing only when pyproject.toml changed) and run the
# main job: the pick-and-place with contact (scenarios/pick_and_place.yaml), written to
# outputs/pick_and_place/ (see README; --overwrite keeps any file of yours in it). The
# arms extra brings the other arms and Rethink's meshes, which the replay draws Baxter with.
# The run goes through scripts/fast_malloc.sh: tcmalloc where Debian's libtcmalloc-minimal4
# is installed, glibc's malloc otherwise (BAXTER_NASH_MALLOC=glibc), the physics the same.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup_venv.sh campaign,arms
exec bash scripts/fast_malloc.sh .venv/bin/baxter-nash run --config scenarios/pick_and_place.yaml --overwrite "$@"
