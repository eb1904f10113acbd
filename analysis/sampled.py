"""The error system under a sampled controller with a delay: its exact discretisation.

The continuous error dynamics e' = A e + B w (w = -sum_i u_i, spec eqs. (10)-(12)) see a
command held over each period h (zero-order hold) and computed from the error m
periods earlier, w_k = -K e_(k-m). Over one period, e_(k+1) = Phi e_k + Gamma w_k with
Phi = expm(A h) and Gamma = int_0^h expm(A s) ds B (both from one matrix exponential).
With the last m commands as extra states the loop is a linear map whose spectral
radius says whether it is stable; `largest_stable_delay` finds the delay at which it
stops being.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla


def zoh_discretisation(A, B, h):
    """(Phi, Gamma) of e' = A e + B w with w held over [0, h]."""
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = sla.expm(M * h)
    return E[:n, :n], E[:n, n:]


def sampled_delayed_loop(A, B, K, h, m):
    """The closed-loop map of z_k = [e_k; w_(k-m); ...; w_(k-1)] (sparse), where
    w_k = -K e_k is computed at tick k and acts over [t_(k+m), t_(k+m+1))."""
    Phi, Gamma = zoh_discretisation(A, B, h)
    n, p = B.shape
    if m == 0:
        return sp.csr_matrix(Phi - Gamma @ K)
    size = n + m * p
    F = sp.lil_matrix((size, size))
    F[:n, :n] = Phi
    F[:n, n:n + p] = Gamma                        # the oldest command acts now
    for j in range(m - 1):                         # the queue moves up by one
        F[n + j * p:n + (j + 1) * p, n + (j + 1) * p:n + (j + 2) * p] = np.eye(p)
    F[n + (m - 1) * p:, :n] = -K                   # the command computed now joins it
    return F.tocsr()


def spectral_radius(F):
    """Largest eigenvalue modulus of a (sparse) matrix."""
    if F.shape[0] <= 2500:
        return float(np.max(np.abs(np.linalg.eigvals(F.toarray()))))
    w = spla.eigs(F, k=3, which="LM", return_eigenvectors=False, tol=1e-10, maxiter=20000)
    return float(np.max(np.abs(w)))


def decoupled_parts(A, B, K, rel_tol=1e-12):
    """The loop split into independent parts: lists (states, inputs) such that no state
    or input of one part couples to another's through A, B or K, entries below rel_tol
    of each matrix's largest counting as zero (the paper's games decouple joint by
    joint)."""
    n, p = B.shape
    parent = list(range(n + p))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    def join(i, j):
        parent[find(i)] = find(j)
    def big(M):
        return np.nonzero(np.abs(M) > rel_tol * max(1e-300, float(np.max(np.abs(M)))))
    for i, j in zip(*big(A)):
        join(i, j)
    for i, k in zip(*big(B)):
        join(i, n + k)
    for k, j in zip(*big(K)):
        join(n + k, j)
    parts = {}
    for i in range(n + p):
        parts.setdefault(find(i), []).append(i)
    return [([i for i in g if i < n], [i - n for i in g if i >= n]) for g in parts.values()
            if any(i < n for i in g)]


def delayed_spectral_radius(A, B, K, h, m):
    """Spectral radius of the sampled loop with delay m, part by part."""
    radius = 0.0
    for states, inputs in decoupled_parts(A, B, K):
        S, U = np.ix_(states, states), np.ix_(states, inputs)
        F = sampled_delayed_loop(A[S], B[U], K[np.ix_(inputs, states)], h, m)
        radius = max(radius, spectral_radius(F))
    return radius


def _part_radius(A, B, K, h, part):
    states, inputs = part
    S, U = np.ix_(states, states), np.ix_(states, inputs)
    return lambda m: spectral_radius(sampled_delayed_loop(A[S], B[U], K[np.ix_(inputs, states)],
                                                          h, m))


def _first_unstable(rho, below, max_steps):
    """The smallest m < below (or any, below None) with rho(m) >= 1, by galloping then
    bisection; None when rho stays below 1 there."""
    hi = 1 if below is None else below
    if below is None:
        while rho(hi) < 1.0:
            hi *= 2
            if hi > max_steps:
                raise ValueError(f"max_steps: still stable at {hi // 2} periods; raise the bound")
    elif rho(hi) < 1.0:
        return None
    if rho(0) >= 1.0:
        return 0
    lo = 0
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if rho(mid) < 1.0 else (lo, mid)
    return hi


def largest_stable_delay(A, B, K, h, max_steps=100000):
    """(m, spectral radius at m, at m + 1): the largest delay in periods h for which the
    sampled loop stays stable (None when even m = 0 is unstable).

    The loop is stable when every decoupled part is, so the answer is the smallest of
    the parts' first unstable delays, less one; each part after the first is searched
    only below the best so far. Raises ValueError when stable at max_steps."""
    first = None
    for part in decoupled_parts(A, B, K):
        found = _first_unstable(_part_radius(A, B, K, h, part), first, max_steps)
        if found is not None:
            first = found
    if first == 0:
        return None, delayed_spectral_radius(A, B, K, h, 0), delayed_spectral_radius(A, B, K, h, 1)
    m = first - 1
    return m, delayed_spectral_radius(A, B, K, h, m), delayed_spectral_radius(A, B, K, h, m + 1)


def unit_crossings(eigs, grid, midpoint):
    """[(frequency, mu)] at every frequency where an eigenvalue mu of eigs(frequency) has
    modulus 1: the sorted moduli scanned on the grid, each crossing of 1 refined by 60
    bisections with midpoint(lo, hi), mu the eigenvalue nearest the unit circle there."""
    moduli = np.array([np.sort(np.abs(eigs(w))) for w in grid]) - 1.0
    found = []
    for k in range(moduli.shape[1]):
        for i in np.nonzero(np.sign(moduli[:-1, k]) * np.sign(moduli[1:, k]) < 0)[0]:
            lo, hi, s_lo = grid[i], grid[i + 1], np.sign(moduli[i, k])
            for _ in range(60):
                mid = midpoint(lo, hi)
                s = np.sign(np.sort(np.abs(eigs(mid)))[k] - 1.0)
                lo, hi = (mid, hi) if s == s_lo else (lo, mid)
            w = midpoint(lo, hi)
            mu = eigs(w)
            found.append((w, mu[np.argmin(np.abs(np.abs(mu) - 1.0))]))
    return found


def continuous_delay_margin(A, B, K, w_min=1e-3, w_max=1e3, n_grid=4000):
    """The smallest delay tau for which e' = A e - B K e(t - tau) loses stability.

    On a crossing s = jw, det(I + G(jw) exp(-jw tau)) = 0 with G(jw) = K (jwI - A)^-1 B,
    so an eigenvalue mu of G(jw) has |mu| = 1 and tau = arg(-mu) / w (mod 2 pi / w).
    The crossings are found on a log grid of w (`unit_crossings`) and the smallest tau
    returned (inf: no crossing, the loop is stable for every delay). Requires A - B K
    Hurwitz.
    """
    n = A.shape[0]

    def eigs(w):
        return np.linalg.eigvals(K @ np.linalg.solve(1j * w * np.eye(n) - A, B))
    crossings = unit_crossings(eigs, np.geomspace(w_min, w_max, n_grid),
                               lambda lo, hi: np.sqrt(lo * hi))
    return min((float(np.mod(np.angle(-mu), 2 * np.pi) / w) for w, mu in crossings),
               default=np.inf)


def lifted_delay_loop(F, G, H, m):
    """The map of z_k = [x_k; b_1; ...; b_m] for x_(k+1) = F x_k + G b_m, b_1' = H x_k,
    b_(j+1)' = b_j: a loop x_(k+1) = F x_k + G H x_(k-m) whose feedback H x is m periods
    late (sparse; m = 0: F + G H). sampled_delayed_loop is the case F = Phi, G = Gamma,
    H = -K."""
    n, p = G.shape
    if m == 0:
        return sp.csr_matrix(F + G @ H)
    size = n + m * p
    Z = sp.lil_matrix((size, size))
    Z[:n, :n] = F
    Z[:n, n + (m - 1) * p:] = G
    Z[n:n + p, :n] = H
    for j in range(m - 1):
        Z[n + (j + 1) * p:n + (j + 2) * p, n + j * p:n + (j + 1) * p] = np.eye(p)
    return Z.tocsr()


def delay_margin_periods(F, G, H, n_grid=6000, theta_min=1e-6):
    """(m, theta): the delay, in (real) periods, at which the loop x_(k+1) = F x_k +
    G H x_(k-m) first has a root on the unit circle, and the frequency there (rad per
    period), by frequency sweeping: on z = exp(j theta) the characteristic equation
    det(z I - F) det(I - z^-m L(z)) = 0, L = H (zI - F)^-1 G, needs an eigenvalue mu of L
    with |mu| = 1 and m theta = arg(mu) (mod 2 pi); the crossings are found on a grid of
    theta in (0, pi], log-spaced below 0.1 (`unit_crossings`). (inf, None: no crossing,
    stable for every delay.) Requires F + G H Schur stable; the largest stable whole
    delay is ceil(m) - 1 (largest_stable_delay_of)."""
    eye = np.eye(F.shape[0])

    def eigs(theta):
        return np.linalg.eigvals(H @ np.linalg.solve(np.exp(1j * theta) * eye - F, G))
    grid = np.concatenate([np.geomspace(theta_min, 0.1, n_grid // 2),
                           np.linspace(0.1, np.pi, n_grid // 2)[1:]])
    crossings = unit_crossings(eigs, grid, lambda lo, hi: 0.5 * (lo + hi))
    return min(((float(np.mod(np.angle(mu), 2 * np.pi) / theta), theta)
                for theta, mu in crossings), default=(np.inf, None))


def largest_stable_delay_of(F, G, H, max_steps=100000):
    """(m, spectral radius at m, at m + 1, crossing frequency theta in rad per period):
    the largest whole delay m of the loop of `lifted_delay_loop` that keeps it stable
    (None when m = 0 is not), by frequency sweeping (delay_margin_periods), its
    neighbours' radii from the lifted map where that is small enough to be exact
    (None where it is not)."""
    if spectral_radius(lifted_delay_loop(F, G, H, 0)) >= 1.0:
        return None, None, None, None
    m_real, theta = delay_margin_periods(F, G, H)
    if not np.isfinite(m_real) or m_real > max_steps:
        return np.inf, None, None, None
    m = int(np.ceil(m_real)) - 1

    def rho(k):
        size = F.shape[0] + k * G.shape[1]
        return spectral_radius(lifted_delay_loop(F, G, H, k)) if size <= 700 else None
    return m, rho(m), rho(m + 1), theta
