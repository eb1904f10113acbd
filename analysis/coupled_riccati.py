"""Coupled Riccati equations of the N-player feedback Nash game (spec section 3).

Algebraic (infinite horizon):  0 = A_cl' P_i + P_i A_cl + Q_i + P_i S_i P_i
                                   + sum_{j != i} P_j S_ij P_j,  A_cl = A - sum_j S_j P_j
Differential (finite horizon): -P_i' = (same right side),  P_i(T) = 0   (eqs. (26)-(29))

Only stabilising solutions (A_cl Hurwitz) whose residual is within tolerance are ever
returned; every other outcome raises NashSolveError with the log of what was tried.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla
from scipy.integrate import solve_ivp
from scipy.linalg.lapack import dtrsyl as _trsyl

from .lq_game import LQGame


class NashSolveError(RuntimeError):
    """No stabilising feedback Nash solution was reached; `attempts` says why."""

    def __init__(self, message, attempts=()):
        self.attempts = list(attempts)
        if self.attempts:
            message += "\n" + "\n".join(f"  - {a}" for a in self.attempts)
        super().__init__(message)


@dataclass
class NashSolution:
    """A stabilising solution of the coupled AREs: P_i, K_i = R_ii^-1 B_i' P_i, A_cl."""

    P: list
    K: list
    A_cl: np.ndarray
    residual: float
    iterations: int
    method: str
    attempts: list = field(default_factory=list)

    @property
    def spectral_abscissa(self):
        return spectral_abscissa(self.A_cl)


def spectral_abscissa(M):
    """Largest real part of the eigenvalues of M."""
    return float(np.max(np.linalg.eigvals(M).real))


class _Attempt(Exception):
    """Internal: one strategy ended without an acceptable answer."""


def _solution(game, P, tol, iterations, method, label, attempts=()):
    """The NashSolution of P, or _Attempt when P is not finite, stabilising and within tol."""
    if any(not np.all(np.isfinite(p)) for p in P):
        raise _Attempt(f"{label}: non-finite iterate")
    P = [0.5 * (p + p.T) for p in P]
    K = game.gains(P)
    A_cl = game.closed_loop(K)
    alpha = spectral_abscissa(A_cl)
    if alpha >= 0:
        raise _Attempt(f"{label}: reached a non-stabilising solution "
                       f"(spectral abscissa {alpha:.6g})")
    res = game.relative_residual(P)
    if res > tol:
        raise _Attempt(f"{label}: relative residual {res:.3g} above tol {tol:.3g}")
    return NashSolution(P=P, K=K, A_cl=A_cl, residual=res, iterations=iterations,
                        method=method, attempts=list(attempts))


def _newton_solution(game, P0, tol, max_iter, label):
    """Newton from P0 to an accepted NashSolution (method = label), or _Attempt."""
    P, it = _newton(game, P0, tol, max_iter, label)
    return _solution(game, P, tol, it, label, label)


# --------------------------------------------------------------------------- Newton

_BASIS_CACHE = {}


def _sym_basis(n):
    """The map M -> matrix of X -> M'X + XM on symmetric X, in upper-triangle coordinates.

    With basis E_ab + E_ba (a < b) or E_aa, and output entry (c, d), c <= d:
    (M'E + EM)_cd = M_ac [b=d] + M_bc [a=d] + M_bd [c=a] + M_ad [c=b]  (halved for a = b).
    The map is linear in M: a sparse (m*m, n*n) matrix S with vec(J) = S vec(M).
    """
    if n not in _BASIS_CACHE:
        import scipy.sparse as sp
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


_WORKSPACE = threading.local()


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


def _newton_jacobian(game, P, Acl, basis):
    """LU factors of the Newton system of the coupled AREs in vech coordinates.

    Differentiating the residual F_i in direction (D_1, ..., D_N) gives
    A_cl' D_i + D_i A_cl + sum_{k != i} (D_k M_ik + M_ik' D_k),  M_ik = S_ik P_k - S_k P_i
    (the k = i terms of the A_cl perturbation cancel): every block of the Jacobian is a
    Lyapunov operator X -> M'X + XM. The factors live in a per-thread buffer that the
    next factorisation overwrites.
    """
    iu, S = basis
    N, m = game.N, len(iu[0])
    J = _jacobian_buffer(N * m)
    V = J.T.reshape(N, m, N, m)          # V[k, q, i, r] = J[i m + r, k m + q]
    for i in range(N):
        for k in range(N):
            M = Acl if i == k else game.Sij[i][k] @ P[k] - game.S[k] @ P[i]
            V[k, :, i, :] = (S @ M.ravel()).reshape(m, m).T
    return sla.lu_factor(J, overwrite_a=True, check_finite=False)


def _newton_step_dense(game, F, lu, basis):
    """The Newton (or chord) step D, an (N, n, n) stack, from the LU factors."""
    iu = basis[0]
    n, N, m = game.n, game.N, len(iu[0])
    d = sla.lu_solve(lu, -np.asarray(F)[:, iu[0], iu[1]].ravel(), check_finite=False)
    D = np.zeros((N, n, n))
    D[:, iu[0], iu[1]] = d.reshape(N, m)
    return D + np.triu(D, 1).transpose(0, 2, 1)


def _newton_step_krylov(game, P, F, Acl, tol):
    """Newton step by GMRES, preconditioned with each player's Lyapunov operator."""
    N, n = game.N, game.n
    Ms = [[None if i == k else game.Sij[i][k] @ P[k] - game.S[k] @ P[i]
           for k in range(N)] for i in range(N)]
    lyap_inv = _lyapunov_solver(Acl)[0]

    def unpack(x):
        return [x[i * n * n:(i + 1) * n * n].reshape(n, n) for i in range(N)]

    def apply(x):
        D = unpack(x)
        out = []
        for i in range(N):
            Y = Acl.T @ D[i] + D[i] @ Acl
            for k in range(N):
                if k != i:
                    Y = Y + D[k] @ Ms[i][k] + Ms[i][k].T @ D[k]
            out.append(Y.ravel())
        return np.concatenate(out)

    def prec(x):
        return np.concatenate([lyap_inv(Y).ravel() for Y in unpack(x)])

    size = N * n * n
    A_op = spla.LinearOperator((size, size), matvec=apply)
    M_op = spla.LinearOperator((size, size), matvec=prec)
    rhs = -np.concatenate([f.ravel() for f in F])
    d, info = spla.gmres(A_op, rhs, M=M_op, rtol=tol, atol=0.0, restart=60, maxiter=20)
    if info != 0:
        raise _Attempt(f"GMRES for the Newton step did not converge (info={info})")
    return [0.5 * (D + D.T) for D in unpack(d)]


_DENSE_LIMIT = 600     # unknowns N n(n+1)/2 up to which the Newton system is dense
_CHORD_BELOW = 1e-2   # relative residual below which the Jacobian is reused


def _newton(game, P0, tol, max_iter, label):
    """Newton's method on the coupled AREs, with backtracking and chord steps.

    The Jacobian is refactored while the relative residual is above _CHORD_BELOW and
    after any chord step that does not cut it tenfold; otherwise its LU factors are
    reused (a chord step: near the solution it converges almost as fast, far cheaper).
    """
    P = np.array(P0, dtype=float)
    n, N = game.n, game.N
    dense = N * n * (n + 1) // 2 <= _DENSE_LIMIT
    basis = _sym_basis(n) if dense else None
    F = game.residuals(P)
    res = game.relative_residual_of(F)
    lu, fresh = None, False
    for it in range(1, max_iter + 1):
        if not np.isfinite(res):
            raise _Attempt(f"{label}: diverged (non-finite residual) at iteration {it}")
        try:
            if dense:
                if lu is None:
                    Acl = game.closed_loop_of(P)
                    lu, fresh = _newton_jacobian(game, P, Acl, basis), True
                D = _newton_step_dense(game, F, lu, basis)
            else:
                Acl = game.closed_loop_of(P)
                D, fresh = np.array(_newton_step_krylov(game, P, F, Acl,
                                                        1e-3 * min(1.0, res) + 1e-14)), True
        except (np.linalg.LinAlgError, ValueError):
            raise _Attempt(f"{label}: singular Newton system at iteration {it}") from None
        step = 1.0
        for _ in range(12 if fresh else 1):
            Pn = P + step * D
            Fn = game.residuals(Pn)
            rn = game.relative_residual_of(Fn)
            if rn < res or res < 1e3 * tol:
                break
            step *= 0.5
        if not fresh and not rn < 0.1 * res:
            lu = None              # the chord step was poor: refactor and redo
            if not rn < res:
                continue
        elif rn > _CHORD_BELOW:
            lu = None
        fresh = False
        P, F, res = Pn, Fn, rn
        if res <= tol:
            return list(P), it
        if res > 1e12:
            raise _Attempt(f"{label}: diverged (relative residual {res:.3g}) at iteration {it}")
    raise _Attempt(f"{label}: ran out of iterations ({max_iter}), relative residual {res:.3g}")


# --------------------------------------------------------------------- Lyapunov iterations

def _lyapunov_solver(Acl):
    """(solve, stable): solve(Y) returns X with A_cl' X + X A_cl = Y.

    One real Schur form A_cl = U T U' serves every right side (Bartels-Stewart with
    LAPACK's trsyl on the quasi-triangular T); `stable` says whether A_cl is Hurwitz
    (the diagonal of the standardised real Schur form holds the real parts).
    """
    T, U = sla.schur(Acl, output="real", check_finite=False)

    def solve(Y):
        Xt, scale, info = _trsyl(T, T, U.T @ Y @ U, trana="T")
        if info < 0:
            raise np.linalg.LinAlgError(f"trsyl failed (info={info})")
        return U @ (Xt / scale) @ U.T
    return solve, bool(np.max(np.diag(T)) < 0)


def _policy_evaluation(game, K):
    """Each player's cost matrix X_i under the gains K (Lyapunov equations), or None."""
    solve, stable = _lyapunov_solver(game.closed_loop(K))
    if not stable:
        return None
    X = []
    for i in range(game.N):
        W = game.Q[i] + sum(K[j].T @ game.R[i][j] @ K[j] for j in range(game.N))
        Xi = solve(-W)
        X.append(0.5 * (Xi + Xi.T))
    return X


def _lyapunov_iterations(game, P0, tol, max_iter, label):
    P = P0
    res = game.relative_residual(P)
    for it in range(1, max_iter + 1):
        X = _policy_evaluation(game, game.gains(P))
        if X is None:
            raise _Attempt(f"{label}: iterate {it} is not stabilising "
                           f"(spectral abscissa {spectral_abscissa(game.closed_loop(game.gains(P))):.4g})")
        P = X
        res = game.relative_residual(P)
        if not np.isfinite(res) or res > 1e12:
            raise _Attempt(f"{label}: diverged at iteration {it}")
        if res <= tol:
            return P, it
    raise _Attempt(f"{label}: ran out of iterations ({max_iter}), relative residual {res:.3g}")


def team_start(game, lyapunov_steps=3):
    """Stabilising start: the team-optimal LQR gains, then a few Lyapunov iterations.

    The team problem uses all inputs at once with weight blkdiag(R_ii) and state weight
    the PSD part of sum_i Q_i (plus a small floor), so it is always well posed. Each
    player's cost under those gains, improved by `lyapunov_steps` Lyapunov iterations
    (kept only while they stay stabilising), starts Newton within a few steps of the
    solution.
    """
    from pydrake.systems.controllers import LinearQuadraticRegulator

    Qt = sum(game.Q)
    w, V = np.linalg.eigh(Qt)
    floor = 1e-3 * max(1.0, float(np.max(np.abs(w))))
    Qt = (V * np.maximum(w, floor)) @ V.T
    Ball = np.hstack(game.B)
    Rt = sla.block_diag(*[game.R[i][i] for i in range(game.N)])
    Kt, _ = LinearQuadraticRegulator(game.A, Ball, Qt, Rt)
    K, col = [], 0
    for B in game.B:
        K.append(Kt[col:col + B.shape[1], :])
        col += B.shape[1]
    X = _policy_evaluation(game, K)
    res = game.relative_residual(X) if X is not None else None
    for _ in range(lyapunov_steps if X is not None else 0):
        Xn = _policy_evaluation(game, game.gains(X))
        rn = game.relative_residual(Xn) if Xn is not None else np.inf
        if not rn < res:
            break
        X, res = Xn, rn
    return X


# ------------------------------------------------------------------------------ DRE

def _pack(P):
    return np.concatenate([p.ravel() for p in P])


def _unpack(y, N, n):
    return [y[i * n * n:(i + 1) * n * n].reshape(n, n) for i in range(N)]


def _dre_rhs(game):
    N, n = game.N, game.n

    def rhs(tau, y):
        # dP/dtau with tau = T - t: equals the algebraic residual (spec eq. (26)-(27)).
        return _pack(game.residuals(_unpack(y, N, n)))
    return rhs


def _escape_bound(game):
    return 1e8 * max(1.0, max(float(np.max(np.abs(q))) for q in game.Q))


def _integrate_dre(game, tau_end, rtol, atol, dense, stop_at_steady=None):
    N, n = game.N, game.n
    bound = _escape_bound(game)

    def escape(tau, y):
        return bound - np.max(np.abs(y))
    escape.terminal = True
    events = [escape]
    if stop_at_steady is not None:
        def steady(tau, y):
            return game.relative_residual(_unpack(y, N, n)) - stop_at_steady
        steady.terminal = True
        steady.direction = -1
        events.append(steady)
    sol = solve_ivp(_dre_rhs(game), (0.0, tau_end), np.zeros(N * n * n), method="DOP853",
                    rtol=rtol, atol=atol, dense_output=dense, events=events)
    escaped = len(sol.t_events[0]) > 0 or not sol.success
    return sol, escaped


def _dre_steady(game, label, tau_max=None):
    scale = max(1.0, np.linalg.norm(game.A, 2)) + max(np.linalg.norm(s, 2) for s in game.S)
    tau_max = tau_max or 2e3 / max(1e-3, min(1.0, scale)) + 2e3
    sol, escaped = _integrate_dre(game, tau_max, 1e-9, 1e-12, False, stop_at_steady=1e-8)
    if escaped:
        t_esc = sol.t[-1]
        raise _Attempt(f"{label}: escaped in finite time ({t_esc:.6g} before the horizon's end, "
                       "the DRE from P(T) = 0 blows up)")
    if len(sol.t_events[1]) == 0:
        P = _unpack(sol.y[:, -1], game.N, game.n)
        raise _Attempt(f"{label}: no steady state within {tau_max:.3g} time units "
                       f"(relative residual {game.relative_residual(P):.3g})")
    return _unpack(sol.y_events[1][0], game.N, game.n)


# ------------------------------------------------------------------------- public API

_METHODS = ("auto", "newton", "lyapunov", "dre")


def solve_nash_care(game: LQGame, method="auto", initial=None, tol=1e-12, max_iter=None):
    """Stabilising solution of the coupled AREs (spec section 3).

    method:
      "newton"   Newton's method on the coupled equations (dense Jacobian for small
                 games, GMRES with a Lyapunov preconditioner for large ones), from
                 `initial` or from the team start (see `team_start`).
      "lyapunov" Lyapunov iterations (Li-Gajic): P_i <- cost of player i under the gains
                 of the previous iterate; polished by Newton once close.
      "dre"      the paper's way: integrate the coupled DREs backward from P(T) = 0 to
                 steady state, then polish with Newton to `tol`.
      "auto"     Newton from `initial` if given; else Newton from the team start; else
                 Lyapunov iterations then Newton; else the DRE limit; else a multi-start
                 search (`find_equilibria`). The first stabilising answer wins.

    Which equilibrium "auto" picks when there are several: the one Newton's method
    reaches from the team-optimal start (each player's cost under the cooperative LQR),
    a stabilising point; in the presets and tests this coincides with the limit of
    the finite-horizon game (the "dre" method), which is the equilibrium the paper means.
    To pick another, list them with `find_equilibria` and pass one as `initial`.
    """
    if not isinstance(game, LQGame):
        raise TypeError(f"game: expected an analysis.LQGame, got {type(game).__name__}")
    if method not in _METHODS:
        raise ValueError(f"method: {method!r} is not one of {', '.join(_METHODS)}")
    if not (tol > 0):
        raise ValueError(f"tol: must be positive, got {tol}")
    if initial is not None:
        initial = [np.array(p, dtype=float) for p in
                   (initial.P if isinstance(initial, NashSolution) else initial)]
        if len(initial) != game.N or any(p.shape != (game.n, game.n) for p in initial):
            raise ValueError(f"initial: expected {game.N} matrices of shape "
                             f"({game.n}, {game.n})")
    newton_iter = max_iter or 100
    attempts = []

    def run(label, fn):
        try:
            P, it = fn()
            return _solution(game, P, tol, it, label.split(" ")[0], label,
                             attempts + [f"{label}: converged in {it} iterations"])
        except _Attempt as a:
            attempts.append(str(a))
            return None

    def newton_from(P0, label):
        return run(label, lambda: _newton(game, P0, tol, newton_iter, label))

    def lyap_then_newton(P0, label):
        def fn():
            P, it = _lyapunov_iterations(game, P0, max(tol, 1e-6), max_iter or 500, label)
            P, it2 = _newton(game, P, tol, 30, label + " (Newton polish)")
            return P, it + it2
        return run(label, fn)

    def dre_then_newton(label):
        def fn():
            P = _dre_steady(game, label)
            P, it = _newton(game, P, tol, 30, label + " (Newton polish)")
            return P, it
        return run(label, fn)

    def start():
        X = team_start(game)
        if X is None:
            attempts.append("team start: the team LQR gains do not stabilise")
        return X

    if method == "newton":
        P0 = initial if initial is not None else start()
        sol = newton_from(P0, "newton") if P0 is not None else None
    elif method == "lyapunov":
        P0 = initial if initial is not None else start()
        sol = lyap_then_newton(P0, "lyapunov") if P0 is not None else None
    elif method == "dre":
        sol = dre_then_newton("dre")
    else:
        sol = None
        if initial is not None:
            sol = newton_from(initial, "newton from initial")
        P0 = None
        if sol is None:
            P0 = start()
            if P0 is not None:
                sol = newton_from(P0, "newton from team start")
        if sol is None and P0 is not None:
            sol = lyap_then_newton(P0, "lyapunov from team start")
        if sol is None:
            sol = dre_then_newton("dre")
        if sol is None:
            from .equilibria import find_equilibria
            found = find_equilibria(game, tol=tol, try_dre=False)
            if found:
                sol = found[0]
                sol.method = "search"
                sol.attempts = attempts + [f"multi-start search: {len(found)} equilibria"]
            else:
                attempts.append("multi-start search: no stabilising solution found")
    if sol is None:
        raise NashSolveError(f"solve_nash_care(method={method!r}): no stabilising solution "
                             "of the coupled AREs was reached", attempts)
    return sol


@dataclass
class NashDRESolution:
    """Finite-horizon feedback Nash solution: P_i(t), K_i(t) on [0, horizon], P_i(horizon) = 0."""

    game: LQGame
    horizon: float
    _sol: object

    @property
    def times(self):
        return self.horizon - self._sol.t[::-1]

    def P(self, t):
        t = float(t)
        if not (-1e-12 <= t <= self.horizon * (1 + 1e-12)):
            raise ValueError(f"t: {t} is outside [0, {self.horizon}]")
        y = self._sol.sol(min(max(self.horizon - t, 0.0), self.horizon))
        return [0.5 * (p + p.T) for p in _unpack(y, self.game.N, self.game.n)]

    def K(self, t):
        return self.game.gains(self.P(t))


def solve_nash_dre(game: LQGame, horizon, rtol=1e-11, atol=1e-13):
    """Coupled DREs (26)-(29) on [0, horizon] with P_i(horizon) = 0, dense output.

    Raises NashSolveError on a finite escape, giving the time t at which P blows up.
    """
    if not isinstance(game, LQGame):
        raise TypeError(f"game: expected an analysis.LQGame, got {type(game).__name__}")
    if not (np.isfinite(horizon) and horizon > 0):
        raise ValueError(f"horizon: must be a positive finite time, got {horizon}")
    sol, escaped = _integrate_dre(game, float(horizon), rtol, atol, True)
    if escaped:
        t = float(horizon) - sol.t[-1]
        raise NashSolveError(f"solve_nash_dre: the coupled DREs escape in finite time: "
                             f"|P| exceeds {_escape_bound(game):.3g} at t = {t:.6g} "
                             f"(horizon {horizon})",
                             [f"backward integration stopped {sol.t[-1]:.6g} before T"])
    return NashDRESolution(game, float(horizon), sol)
