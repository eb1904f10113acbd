#!/usr/bin/env bash
# Set up the virtual environment (installing only when pyproject.toml changed) and run the
# whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup_venv.sh test
exec .venv/bin/python -m pytest "$@"
