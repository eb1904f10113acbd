"""Newton's method on the coupled algebraic Riccati equations (spec section 3).

Differentiating the residual F_i in direction (D_1, ..., D_N) gives
    A_cl' D_i + D_i A_cl + sum_{k != i} (D_k M_ik + M_ik' D_k),  M_ik = S_ik P_k - S_k P_i
(the k = i terms of the A_cl perturbation cancel): every block of the Jacobian is a
Lyapunov operator X -> M'X + XM. Small games assemble it densely in vech coordinates;
large ones solve each step by GMRES preconditioned with A_cl's Lyapunov operator.
"""

from __future__ import annotations

import threading

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from baxter_nash.analysis.lq_game import LQGame
from baxter_nash.analysis.lyapunov import lyapunov_solver
from baxter_nash.analysis.solution import SolverAttemptError

DENSE_LIMIT = 600     # unknowns N n(n+1)/2 up to which the Newton system is dense
CHORD_BELOW = 1e-2    # relative residual below which the Jacobian is reused

_BASIS_CACHE = {}
_WORKSPACE = threading.local()


def sym_basis(n):
    """The map M -> matrix of X -> M'X + XM on symmetric X, in upper-triangle coordinates.

    With basis E_ab + E_ba (a < b) or E_aa, and output entry (c, d), c <= d:
    (M'E + EM)_cd = M_ac [b=d] + M_bc [a=d] + M_bd [c=a] + M_ad [c=b]  (halved for a = b).
    The map is linear in M: a sparse (m*m, n*n) matrix S with vec(J) = S vec(M).
    """
    if n not in _BASIS_CACHE:
        iu = np.triu_indices(n)
        m = len(iu[0])
        c, d = iu[0][:, None], iu[1][:, None]
        a, b = iu[0][None, :], iu[1][None, :]
        half = np.where(a == b, 0.5, 1.0)
        rows, cols, vals = [], [], []
        for idx, w in (((a * n + c), (b == d) * half), ((b * n + c), (a == d) * half),
                       ((b * n + d), (c == a) * half), ((a * n + d), (c == b) * half)):
            r, q = np.nonzero(w)
            rows.append(r * m + q)
            cols.append(idx[r, q])
            vals.append(w[r, q])
        S = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(m * m, n * n))
        _BASIS_CACHE[n] = (iu, S)
    return _BASIS_CACHE[n]


def _jacobian_buffer(size):
    """A reusable Fortran-ordered (size, size) buffer, one per thread.

    Allocating a fresh matrix of a few hundred kB per factorisation costs more in page
    faults than the LU itself on small games, so the buffer is kept between calls.
    """
    buf = getattr(_WORKSPACE, "jacobian", None)
    if buf is None or buf.shape[0] != size:
        buf = np.empty((size, size), order="F")
        _WORKSPACE.jacobian = buf
    return buf


def _coupling(game, P, i, k):
    """M_ik = S_ik P_k - S_k P_i, the block coupling player k's step into F_i."""
    return game.Sij[i][k] @ P[k] - game.S[k] @ P[i]


def _jacobian_lu(game, P, Acl, basis):
    """LU factors of the dense Newton system, in a buffer the next factorisation reuses."""
    iu, S = basis
    N, m = game.N, len(iu[0])
    J = _jacobian_buffer(N * m)
    V = J.T.reshape(N, m, N, m)          # V[k, q, i, r] = J[i m + r, k m + q]
    for i in range(N):
        for k in range(N):
            M = Acl if i == k else _coupling(game, P, i, k)
            V[k, :, i, :] = (S @ M.ravel()).reshape(m, m).T
    return sla.lu_factor(J, overwrite_a=True, check_finite=False)


def _dense_step(game, F, lu, basis):
    """The Newton (or chord) step D, an (N, n, n) stack, from the LU factors."""
    upper, lower = vech_indices(game.n)
    N = game.N
    d = sla.lu_solve(lu, -np.asarray(F).reshape(N, -1)[:, upper].ravel(), check_finite=False)
    D = np.empty((N, game.n * game.n))
    D[:, upper] = D[:, lower] = d.reshape(N, -1)
    return D.reshape(N, game.n, game.n)


def vech_indices(n):
    """Flat indices of the upper triangle of an n-by-n matrix, row by row, and of the
    same entries mirrored below the diagonal."""
    if ("vech", n) not in _BASIS_CACHE:
        iu = np.triu_indices(n)
        _BASIS_CACHE[("vech", n)] = (iu[0] * n + iu[1], iu[1] * n + iu[0])
    return _BASIS_CACHE[("vech", n)]


def _krylov_step(game, P, F, Acl, rtol):
    """Newton step by GMRES, preconditioned with A_cl's Lyapunov operator."""
    N, n = game.N, game.n
    Ms = [[None if i == k else _coupling(game, P, i, k) for k in range(N)] for i in range(N)]
    lyap_inv = lyapunov_solver(Acl)[0]

    def unpack(x):
        return x.reshape(N, n, n)

    def apply(x):
        D = unpack(x)
        out = np.empty_like(D)
        for i in range(N):
            Y = Acl.T @ D[i] + D[i] @ Acl
            for k in range(N):
                if k != i:
                    Y = Y + D[k] @ Ms[i][k] + Ms[i][k].T @ D[k]
            out[i] = Y
        return out.ravel()

    def prec(x):
        return np.concatenate([lyap_inv(Y).ravel() for Y in unpack(x)])

    size = N * n * n
    A_op = spla.LinearOperator((size, size), matvec=apply)
    M_op = spla.LinearOperator((size, size), matvec=prec)
    d, info = spla.gmres(A_op, -np.asarray(F).ravel(), M=M_op, rtol=rtol, atol=0.0,
                         restart=60, maxiter=20)
    if info != 0:
        raise SolverAttemptError(f"GMRES for the Newton step did not converge (info={info})")
    D = unpack(d)
    return 0.5 * (D + D.transpose(0, 2, 1))


def _line_search(game, P, D, res, tol, tries):
    """(P + s D, its residuals, its relative residual), halving s up to `tries` times
    while the residual does not decrease (taken as is once within 1e3 tol)."""
    step = 1.0
    for _ in range(tries):
        Pn = P + step * D
        Fn = game.residuals(Pn)
        rn = game.relative_residual_of(Fn)
        if rn < res or res < 1e3 * tol:
            break
        step *= 0.5
    return Pn, Fn, rn


def newton(game: LQGame, P0, tol, max_iter, label):
    """Newton's method with backtracking and chord steps; returns (P, iterations).

    The Jacobian is refactored while the relative residual is above CHORD_BELOW and
    after any chord step that does not cut it tenfold; otherwise its LU factors are
    reused (a chord step: near the solution it converges almost as fast, far cheaper).
    Converged when the relative residual is within max(tol, the rounding floor at P).
    """
    P = np.array(P0, dtype=float)
    dense = game.N * game.n * (game.n + 1) // 2 <= DENSE_LIMIT
    basis = sym_basis(game.n) if dense else None
    F = game.residuals(P)
    res = game.relative_residual_of(F)
    floor = game.residual_floor(P)     # refreshed once the residual comes near it
    lu = None
    for it in range(1, max_iter + 1):
        if not np.isfinite(res):
            raise SolverAttemptError(f"{label}: diverged (non-finite residual) at iteration {it}")
        fresh = lu is None or not dense
        try:
            if dense:
                if lu is None:
                    lu = _jacobian_lu(game, P, game.closed_loop_of(P), basis)
                D = _dense_step(game, F, lu, basis)
            else:
                D = _krylov_step(game, P, F, game.closed_loop_of(P), 1e-3 * min(1.0, res) + 1e-14)
        except (np.linalg.LinAlgError, ValueError):
            raise SolverAttemptError(f"{label}: singular Newton system at iteration {it}") from None
        Pn, Fn, rn = _line_search(game, P, D, res, tol, 12 if fresh else 1)
        if not fresh and not rn < 0.1 * res:
            lu = None              # the chord step was poor: refactor and redo
            if not rn < res:
                continue
        elif rn > CHORD_BELOW:
            lu = None
        P, F, res = Pn, Fn, rn
        if res <= tol:
            return list(P), it
        if res <= 1e3 * floor:
            floor = game.residual_floor(P)
            if res <= floor:
                return list(P), it
        if res > 1e12:
            raise SolverAttemptError(f"{label}: diverged (relative residual {res:.3g}) at "
                                     f"iteration {it}")
    raise SolverAttemptError(f"{label}: ran out of iterations ({max_iter}), relative "
                             f"residual {res:.3g} (rounding floor "
                             f"{game.residual_floor(P):.3g})")
