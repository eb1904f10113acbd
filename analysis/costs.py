"""The players' running costs J_i(t) of eqs. (13)-(14), from sampled e(t) and u_j(t)."""

from __future__ import annotations

import numpy as np
from scipy.integrate import cumulative_simpson


def cost_rates(Q, R, e, u):
    """1/2 (e' Q_i e + sum_j u_j' R_ij u_j) at every sample, as (n_samples, N).

    Q: N state weights; R: N x N input weights; e: (n_samples, n); u: N arrays
    (n_samples, m_j).
    """
    N = len(Q)
    rates = np.stack([np.einsum("ti,ij,tj->t", e, Q[i], e) for i in range(N)], axis=1)
    for j, uj in enumerate(u):
        rates += np.stack([np.einsum("ti,ij,tj->t", uj, R[i][j], uj) for i in range(N)], axis=1)
    return 0.5 * rates


def running_costs(t, Q, R, e, u):
    """J_i(t) = integral from t[0] of the cost rate, by composite Simpson on the samples
    (exact for piecewise cubics; the closed-loop tests compare it with 1/2 e0' P_i e0)."""
    rates = cost_rates(Q, R, e, u)
    if len(t) < 3:
        raise ValueError(f"t: {len(t)} samples; the cost integral needs at least 3")
    return cumulative_simpson(rates, x=np.asarray(t, dtype=float), axis=0, initial=0.0)
