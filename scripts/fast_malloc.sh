#!/usr/bin/env bash
# Run a command with tcmalloc as its malloc where Debian's libtcmalloc-minimal4 is installed
# (apt-get install libtcmalloc-minimal4), and unchanged where it is not. Drake's discrete
# contact step allocates many small blocks a step: tcmalloc runs the main job faster, the
# block's path the same to the bit (README, Performance). The run's metrics.json and the
# benchmark's JSON record the malloc they ran on.
# Usage: bash scripts/fast_malloc.sh COMMAND [ARGS...]
# BAXTER_NASH_MALLOC=glibc runs the command on glibc's malloc (the default is tcmalloc).
set -euo pipefail
choice="${BAXTER_NASH_MALLOC:-tcmalloc}"
case "$choice" in
  tcmalloc|glibc) ;;
  *) echo "BAXTER_NASH_MALLOC: '$choice' is invalid; write tcmalloc (the default) or glibc" >&2
     exit 2 ;;
esac
if [ "$#" -eq 0 ]; then
  echo "fast_malloc.sh: no command given; usage: bash scripts/fast_malloc.sh COMMAND [ARGS...]" >&2
  exit 2
fi
# A tcmalloc already preloaded (by a parent) is dropped first, so that glibc means glibc.
kept=()
IFS=': ' read -ra preloads <<< "${LD_PRELOAD:-}"
for p in "${preloads[@]}"; do [[ "$p" == *libtcmalloc* ]] || kept+=("$p"); done
lib=""
if [ "$choice" = tcmalloc ]; then
  for dir in "/usr/lib/$(uname -m)-linux-gnu" /usr/lib64 /usr/lib /usr/local/lib; do
    if [ -e "$dir/libtcmalloc_minimal.so.4" ]; then lib="$dir/libtcmalloc_minimal.so.4"; break; fi
  done
  if [ -z "$lib" ]; then
    echo "fast_malloc.sh: libtcmalloc_minimal.so.4 not found, so glibc's malloc (slower;" \
         "apt-get install libtcmalloc-minimal4)" >&2
  fi
fi
parts=(${lib:+"$lib"} "${kept[@]}")
LD_PRELOAD="$(IFS=:; echo "${parts[*]}")"
if [ -n "$LD_PRELOAD" ]; then export LD_PRELOAD; else unset LD_PRELOAD; fi
exec "$@"
