"""Following an equilibrium branch as a model error grows, without jumping branches."""

from __future__ import annotations

import numpy as np


def follow_branch(evaluate, lo, hi, steps=24, spacing="geometric", tol=1e-3,
                  distance=None, max_move=np.inf):
    """Largest parameter in [lo, hi] up to which a continued equilibrium stays stable.

    evaluate(value, guess) -> (stable, state): the equilibrium near `guess` at `value`
    (stable False when none is found near it, or when it is unstable). Adaptive
    continuation from lo: a step that succeeds is accepted and the next one is longer;
    one that fails is halved and retried from the last stable state. A step whose state
    moves by more than max_move (distance(old, new)) fails too: a solver started from
    the last state may converge to another branch, and a shorter step tells a steep
    branch (it then moves less) from a jump (it does not). The first step is
    (hi - lo) / steps, in log space for spacing "geometric" (lo > 0) and in the parameter
    itself for "linear". Stops when a failing step is below tol (relative). hi may lie
    below lo. Returns (value, bracketed, state); bracketed False: stable all the way to hi.
    """
    stable, state = evaluate(lo, None)
    if not stable:
        raise ValueError(f"follow_branch: not stable at the start of the branch ({lo})")
    geometric = spacing == "geometric"
    to_s = np.log if geometric else (lambda x: x)
    from_s = np.exp if geometric else (lambda x: x)
    s, s_end = to_s(lo), to_s(hi)
    h = (s_end - s) / steps                  # signed: hi may be below lo
    good = lo
    while (s_end - s) * np.sign(h) > 0:
        s_try = s + h if (s_end - s - h) * np.sign(h) > 0 else s_end
        v = float(hi) if s_try == s_end else float(from_s(s_try))
        ok, new = evaluate(v, state)
        if ok and distance is not None and distance(state, new) > max_move:
            ok = False
        if ok:
            s, good, state = s_try, v, new
            h *= 1.5
        else:
            h *= 0.5
            if abs(float(from_s(s + h)) - good) <= tol * max(1.0, abs(good)):
                return good, True, state
    return good, False, state
