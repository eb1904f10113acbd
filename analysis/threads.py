"""One BLAS thread for small matrices (threadpoolctl).

The game's matrices are small (14 by 14 states, a 210-unknown Newton system): a second
BLAS thread cannot speed them up, and where the other core is busy it waits for it.
With two other processes keeping both cores busy, the paper game's solve took 89 ms
(median of 40) with the threads BLAS takes by itself and 15 ms on one thread
(scripts/bench_simulation.py, "nash_solve"). `small_matrices` runs a function with
BLAS (and OpenMP) limited to one thread and restores the caller's setting after it;
campaign workers run whole runs so.
"""

from __future__ import annotations

import functools

_CONTROLLER = []


def _controller():
    """threadpoolctl's view of the loaded thread pools, found once (it costs ~10 ms)."""
    if not _CONTROLLER:
        from threadpoolctl import ThreadpoolController
        _CONTROLLER.append(ThreadpoolController())
    return _CONTROLLER[0]


def one_blas_thread():
    """A context in which BLAS and OpenMP use one thread (about 50 us to enter)."""
    return _controller().limit(limits=1)


def small_matrices(fn):
    """Decorate a function of small dense matrices to run on one BLAS thread."""
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with one_blas_thread():
            return fn(*args, **kwargs)
    return wrapper
