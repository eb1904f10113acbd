"""Which malloc this process runs on, for the record beside its wall times.

Drake's discrete contact step (SAP) allocates and frees small blocks many times a step;
`scripts/fast_malloc.sh` runs a command with tcmalloc preloaded where Debian's
libtcmalloc-minimal4 is installed (faster, the block's path the same to the bit: README,
Performance). A wall time or real-time factor is recorded with the malloc it ran on.
"""

PRELOADABLE = (("libtcmalloc", "tcmalloc"), ("libjemalloc", "jemalloc"),
               ("libmimalloc", "mimalloc"))


def malloc_in_use(maps="/proc/self/maps"):
    """'tcmalloc', 'jemalloc' or 'mimalloc' when that library is mapped into this process
    (it then serves every malloc), 'glibc' when none is, 'unknown' without /proc."""
    try:
        with open(maps) as f:
            text = f.read()
    except OSError:
        return "unknown"
    return next((name for lib, name in PRELOADABLE if lib in text), "glibc")
