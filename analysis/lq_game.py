"""The N-player linear-quadratic differential game (spec sections 2-3).

Player i minimises J_i = 1/2 int e' Q_i e + sum_j u_j' R_ij u_j dt subject to
e' = A e + sum_j B_j u_j  (spec eqs. (10), (13)-(14)).
"""

from __future__ import annotations

import warnings
import numpy as np


class GameSpecError(ValueError):
    """A game's matrices are malformed; the message names the matrix and the fix."""


class IndefiniteWeightWarning(UserWarning):
    """A weight that the theory wants semi-definite is indefinite (accepted on request)."""


_SYM_TOL = 1e-10


def _as_matrix(name, value):
    try:
        m = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise GameSpecError(f"{name}: cannot be read as a real matrix ({exc}); "
                            "pass a 2-D array of numbers") from None
    if m.ndim == 0:
        m = m.reshape(1, 1)
    if m.ndim != 2:
        raise GameSpecError(f"{name}: has {m.ndim} dimensions, expected a 2-D matrix")
    if not np.all(np.isfinite(m)):
        bad = np.argwhere(~np.isfinite(m))[0]
        raise GameSpecError(f"{name}: entry {tuple(int(b) for b in bad)} is "
                            f"{m[tuple(bad)]}; every entry must be finite")
    return m


def _check_symmetric(name, m):
    asym = float(np.max(np.abs(m - m.T))) if m.size else 0.0
    scale = max(1.0, float(np.max(np.abs(m))) if m.size else 1.0)
    if asym > _SYM_TOL * scale:
        raise GameSpecError(
            f"{name}: not symmetric (largest |{name} - {name}'| = {asym:.3g}); only the "
            f"symmetric part enters the cost, so pass ({name} + {name}')/2")
    return 0.5 * (m + m.T)


def _min_eig(m):
    return float(np.linalg.eigvalsh(m)[0]) if m.size else 0.0


def _frozen(m):
    m = np.array(m, dtype=float)
    m.flags.writeable = False
    return m


def _input_matrices(B, n):
    if isinstance(B, np.ndarray) and B.ndim == 2:
        raise GameSpecError("B: got one matrix; pass a list of N input matrices [B_1, ..., B_N]")
    if isinstance(B, np.ndarray) and B.ndim == 3:
        B = list(B)
    if not isinstance(B, (list, tuple)) or len(B) == 0:
        raise GameSpecError("B: must be a non-empty list of N input matrices [B_1, ..., B_N]")
    Bs = []
    for i, b in enumerate(B):
        b = _as_matrix(f"B[{i}]", b)
        if b.shape[0] != n:
            raise GameSpecError(f"B[{i}]: has {b.shape[0]} rows but A is {n}x{n}; "
                                f"B[{i}] must be ({n}, m_{i})")
        Bs.append(b)
    return Bs


def _state_weights(Q, N, n):
    if not isinstance(Q, (list, tuple)) or len(Q) != N:
        got = len(Q) if isinstance(Q, (list, tuple)) else type(Q).__name__
        raise GameSpecError(f"Q: expected a list of N = {N} state weights (one per "
                            f"player), got {got}")
    Qs = []
    for i, q in enumerate(Q):
        q = _as_matrix(f"Q[{i}]", q)
        if q.shape != (n, n):
            raise GameSpecError(f"Q[{i}]: shape {q.shape}, expected ({n}, {n})")
        Qs.append(_check_symmetric(f"Q[{i}]", q))
    return Qs


def _input_weights(R, Bs):
    N = len(Bs)
    if (not isinstance(R, (list, tuple)) or len(R) != N
            or any(not isinstance(r, (list, tuple)) or len(r) != N for r in R)):
        raise GameSpecError(f"R: expected a nested list of {N} x {N} entries, R[i][j] being "
                            "player i's weight on u_j")
    Rs = []
    for i in range(N):
        row = []
        for j in range(N):
            r = _as_matrix(f"R[{i}][{j}]", R[i][j])
            m = Bs[j].shape[1]
            if r.shape != (m, m):
                raise GameSpecError(f"R[{i}][{j}]: shape {r.shape}, expected ({m}, {m}) "
                                    f"to match u_{j} (B[{j}] has {m} columns)")
            row.append(_check_symmetric(f"R[{i}][{j}]", r))
        Rs.append(row)
    for i in range(N):
        lam = _min_eig(Rs[i][i])
        if not lam > 0:
            raise GameSpecError(
                f"R[{i}][{i}]: must be positive definite (smallest eigenvalue "
                f"{lam:.3g}); player index {i} needs a positive weight on its own input")
    return Rs


def _indefinite_weights(Qs, Rs):
    """{name: smallest eigenvalue} of every Q_i and R_ij (j != i) that is indefinite."""
    found = {}

    def check(name, m):
        lam = _min_eig(m)
        if lam < -_SYM_TOL * max(1.0, np.max(np.abs(m))):
            found[name] = lam
    for i, q in enumerate(Qs):
        check(f"Q[{i}]", q)
        for j, r in enumerate(Rs[i]):
            if j != i:
                check(f"R[{i}][{j}]", r)
    return found


def uncontrollable_modes(A, B, tol=1e-9):
    """Eigenvalues of A with Re >= 0 that fail the PBH rank test for (A, B)."""
    n = A.shape[0]
    bad = []
    scale = max(1.0, np.linalg.norm(A, 2), np.linalg.norm(B, 2) if B.size else 0.0)
    for lam in np.linalg.eigvals(A):
        if lam.real < -tol * scale:
            continue
        M = np.hstack([A - lam * np.eye(n), B])
        if np.linalg.svd(M, compute_uv=False)[n - 1] <= tol * scale:
            bad.append(complex(lam))
    return bad


class LQGame:
    """An N-player nonzero-sum LQ differential game, validated on construction.

    A: (n, n). B: list of N (n, m_i). Q: list of N (n, n) state weights.
    R: N x N nested list, R[i][j] player i's weight on u_j, (m_j, m_j).
    allow_indefinite: accept indefinite Q_i and R_ij (j != i), as zero-sum games and
    the paper's own Q need; a warning then lists each indefinite matrix.

    The matrices are read-only after construction; two games are equal only when they
    are the same object.
    """

    def __init__(self, A, B, Q, R, allow_indefinite=False):
        A = _as_matrix("A", A)
        n = A.shape[0]
        if A.shape != (n, n):
            raise GameSpecError(f"A: shape {A.shape} is not square; A must be (n, n)")
        Bs = _input_matrices(B, n)
        N = len(Bs)
        Qs = _state_weights(Q, N, n)
        Rs = _input_weights(R, Bs)
        indefinite = _indefinite_weights(Qs, Rs)
        if indefinite and not allow_indefinite:
            name, lam = next(iter(indefinite.items()))
            raise GameSpecError(
                f"{name}: not positive semi-definite (smallest eigenvalue {lam:.4g}); make "
                "it PSD, or pass allow_indefinite=True for zero-sum or deliberately "
                "indefinite games (indefinite: "
                + ", ".join(f"{k} {v:.4g}" for k, v in indefinite.items()) + ")")
        if indefinite:
            warnings.warn("LQGame: indefinite weights accepted (allow_indefinite=True): "
                          + ", ".join(f"{k} has smallest eigenvalue {v:.4g}"
                                      for k, v in indefinite.items()),
                          IndefiniteWeightWarning, stacklevel=2)
        bad = uncontrollable_modes(A, np.hstack(Bs))
        if bad:
            raise GameSpecError(
                "(A, [B_1 ... B_N]): not stabilisable; the modes "
                + ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in bad)
                + " cannot be moved by any player; add input directions or change A")
        self.A = _frozen(A)
        self.B = [_frozen(b) for b in Bs]
        self.Q = [_frozen(q) for q in Qs]
        self.R = [[_frozen(r) for r in row] for row in Rs]
        self.allow_indefinite = bool(allow_indefinite)
        self.indefinite = dict(indefinite)
        self.q_scale = max(float(np.max(np.abs(q))) for q in Qs) or 1.0   # |Q| scale of residuals
        self._Rinv = [np.linalg.inv(Rs[j][j]) for j in range(N)]
        self._S = _frozen(np.array([Bs[j] @ self._Rinv[j] @ Bs[j].T for j in range(N)]))
        self._Sij = _frozen(np.array([[Bs[j] @ self._Rinv[j] @ Rs[i][j] @ self._Rinv[j] @ Bs[j].T
                                       for j in range(N)] for i in range(N)]))
        self._Q_stack = _frozen(np.array(Qs))

    def __repr__(self):
        return (f"LQGame(n={self.n}, N={self.N}, inputs={[b.shape[1] for b in self.B]}"
                + (", allow_indefinite=True" if self.allow_indefinite else "") + ")")

    @property
    def n(self):
        return self.A.shape[0]

    @property
    def N(self):
        return len(self.B)

    @property
    def S(self):
        """S_j = B_j R_jj^-1 B_j' (spec section 3), an (N, n, n) stack."""
        return self._S

    @property
    def Sij(self):
        """Sij[i][j] = B_j R_jj^-1 R_ij R_jj^-1 B_j' (spec section 3), (N, N, n, n); S_ii = S_i."""
        return self._Sij

    def gains(self, P):
        """K_i = R_ii^-1 B_i' P_i (spec eqs. (33)-(34))."""
        return [self._Rinv[i] @ self.B[i].T @ P[i] for i in range(self.N)]

    def closed_loop(self, gains):
        """A - sum_j B_j K_j."""
        return self.A - sum(B @ K for B, K in zip(self.B, gains))

    def closed_loop_of(self, P):
        """A_cl = A - sum_j S_j P_j (the closed loop of the gains that P gives)."""
        return self.A - np.einsum("jab,jbc->ac", self._S, np.asarray(P, dtype=float))

    def residuals(self, P):
        """Left sides F_i of the coupled algebraic Riccati equations (spec section 3).

        F_i = A_cl' P_i + P_i A_cl + Q_i + sum_j P_j S_ij P_j (S_ii = S_i), as an
        (N, n, n) array, all players at once.
        """
        P = np.asarray(P, dtype=float)
        G = self.closed_loop_of(P).T @ P
        F = G + G.transpose(0, 2, 1) + self._Q_stack + (P[None] @ self._Sij @ P[None]).sum(1)
        return 0.5 * (F + F.transpose(0, 2, 1))

    def relative_residual(self, P):
        """Largest residual entry relative to the largest |Q_i| entry."""
        return self.relative_residual_of(self.residuals(P))

    def relative_residual_of(self, F):
        return float(np.max(np.abs(F))) / self.q_scale

    def residual_floor(self, P):
        """The relative residual that rounding alone leaves at P.

        Forming F_i in floating point errs by about n eps times the magnitudes of its
        terms, |A_cl|'|P_i| + |P_i||A_cl| + |Q_i| + sum_j |P_j||S_ij||P_j|, so no
        iteration can certify a smaller relative residual than this on an
        ill-conditioned game.
        """
        P = np.asarray(P, dtype=float)
        aP = np.abs(P)
        G = np.abs(self.closed_loop_of(P)).T @ aP
        mag = (G + G.transpose(0, 2, 1) + np.abs(self._Q_stack)
               + (aP[None] @ np.abs(self._Sij) @ aP[None]).sum(1))
        return self.n * np.finfo(float).eps * float(np.max(mag)) / self.q_scale
