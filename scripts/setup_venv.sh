#!/usr/bin/env bash
# Create .venv (once) and install this project editable with the given extras, only when
# pyproject.toml or the extras changed since the last install (the stamp below).
# Usage: bash scripts/setup_venv.sh EXTRAS   (e.g. campaign, or test)
set -euo pipefail
cd "$(dirname "$0")/.."
extras="$1"
[ -x .venv/bin/python ] || python3 -m venv .venv
stamp=".venv/.baxter-nash-installed-${extras//,/-}"
want="$(sha256sum pyproject.toml | cut -d' ' -f1)"
if [ -x .venv/bin/baxter-nash ] && [ "$(cat "$stamp" 2>/dev/null)" = "$want" ]; then
  exit 0
fi
.venv/bin/python -m pip install -q --disable-pip-version-check -e ".[${extras}]"
echo "$want" > "$stamp"
