"""The one set of configuration validators: each raises ConfigError naming the field, the
value and the fix ("NAME: VALUE is invalid; FIX")."""

import math

import numpy as np

from baxter_nash.diagrams.config.yaml_schema import ConfigError


def fail(name, value, fix):
    """ConfigError for field `name` holding `value`, with the fix."""
    raise ConfigError(f"{name}: {value!r} is invalid; {fix}")


def _check_finite(name, value, integer):
    kind = (int, np.integer) if integer else (int, float)
    if isinstance(value, bool) or not isinstance(value, kind) or not math.isfinite(value):
        fail(name, value, f"give a finite {'integer' if integer else 'number'}")


def check_number(name, value, low=None, high=None, low_open=True, integer=False):
    """A finite number in (low, high] (or [low, high] with low_open False)."""
    _check_finite(name, value, integer)
    if low is not None and (value <= low if low_open else value < low):
        fail(name, value, f"it must be {'>' if low_open else '>='} {low:g}")
    if high is not None and value > high:
        fail(name, value, f"it must be at most {high:g}")


def check_range(name, value, low=0.0, high=math.inf, integer=False):
    """A finite number in the closed interval [low, high]."""
    _check_finite(name, value, integer)
    if not (low <= value <= high):
        fail(name, value, f"it must lie in [{low:g}, {high:g}]")


def check_integer(name, value, low, high):
    """An integer (not a boolean) in [low, high]."""
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        fail(name, value, f"give an integer in [{low}, {high}]")


def check_whole_periods(name, value, period, rate_field):
    """A duration that is a whole number of `period`s; returns that number."""
    steps = value / period
    if abs(steps - round(steps)) > 1e-6:
        fail(name, value, f"it must be a whole number of {rate_field} periods "
                          f"({period:g} s), e.g. {max(1, math.ceil(steps)) * period:g} (a "
                          "command that misses a tick waits for the next)")
    return int(round(steps))


def check_bool(name, value):
    if not isinstance(value, bool):
        fail(name, value, "write true or false")


def check_choice(name, value, choices):
    if value not in choices:
        fail(name, value, f"choose one of {', '.join(choices)}")


def check_gains(name, values, n, allow_zero=True):
    """n finite non-negative (or, allow_zero False, positive) per-joint numbers."""
    if values is None or len(values) != n:
        got = "none" if values is None else f"{len(values)} values"
        raise ConfigError(f"{name}: {got} given; give {n} per-joint gains")
    for k, v in enumerate(values):
        check_number(f"{name}[{k}]", v, 0.0, low_open=not allow_zero)
