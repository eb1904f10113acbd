"""Games that split into independent subgames, solved all at once (spec section 3).

When the states and inputs fall into groups that no entry of A, B_i, Q_i or R_ij links,
the coupled Riccati equations split: every iterate of Newton's method from the team start
is block diagonal in that grouping, and each block is the same iteration on its group's
subgame. The presets' games split so per joint (one joint's e_q and e_v and each player's
torque on it): the 14-state game is seven 2-state games. Subgames of equal sizes are
solved here as stacks, one NumPy call for all of them; the assembled P_i are accepted on
the whole game as any other method's are (`analysis.solution.accept_solution`).

The steps are the whole game's solve's: the team start (`analysis.lyapunov.team_start`:
each player's cost under the team LQR of the PSD part of sum_i Q_i, floored at 1e-3 of its
largest eigenvalue, and blkdiag(R_ii)) and Newton's method on the residual in vech
coordinates (`analysis.newton`), with backtracking; but no Lyapunov steps after the team
start. On stacks a Lyapunov step costs what a Newton step does, and Newton
converges quadratically: the presets take 5 Newton iterations from the team start itself
against 3 after three Lyapunov steps, and the solve is about 9 % faster.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from baxter_nash.analysis.lq_game import LQGame
from baxter_nash.analysis.newton import sym_basis, vech_indices
from baxter_nash.analysis.solution import SolverAttemptError

LARGEST_SUBGAME = 8     # states of a subgame up to which the stacked solve is used
_DENSE_BASIS = {}


@dataclass(frozen=True)
class Split:
    """states[c]: the whole game's state indices of subgame c; inputs[i][c]: player i's
    input indices in it. Every subgame has the same sizes."""

    states: np.ndarray
    inputs: list

    @property
    def count(self):
        return self.states.shape[0]


def split(game: LQGame):
    """The game's independent subgames, or None when it has one, or they differ in size,
    or one lacks a player's input."""
    offsets = np.cumsum([game.n] + [B.shape[1] for B in game.B])
    labels = _component_labels(game, offsets)
    count = int(labels.max()) + 1
    groups = [_equal_groups(labels[:game.n], count)]
    groups += [_equal_groups(labels[offsets[i]:offsets[i + 1]], count)
               for i in range(game.N)]
    if count < 2 or any(g is None for g in groups) or groups[0].shape[1] > LARGEST_SUBGAME:
        return None
    return Split(groups[0], groups[1:])


def _equal_groups(labels, count):
    """(count, size) indices of the nodes of each label, or None when some label has a
    different number of nodes (or none)."""
    size, rest = divmod(labels.size, count)
    if size == 0 or rest or np.any(np.bincount(labels, minlength=count) != size):
        return None
    return np.argsort(labels, kind="stable").reshape(count, -1)


def _component_labels(game, offsets):
    """Connected components of the graph whose nodes are the states and every player's
    inputs, linked by each nonzero entry of A, Q_i, B_i and R_ij: each node's label is
    the smallest node it reaches (the reach by repeated squaring of the links)."""
    size = offsets[-1]
    link = np.eye(size, dtype=bool)
    n = game.n
    link[:n, :n] |= (game.A != 0) | np.any(np.array(game.Q) != 0, axis=0)
    for j, B in enumerate(game.B):
        cols = slice(offsets[j], offsets[j + 1])
        link[:n, cols] = B != 0
        link[cols, cols] |= np.any([game.R[i][j] != 0 for i in range(game.N)], axis=0)
    reach = (link | link.T).astype(np.float64)
    for _ in range(int(np.ceil(np.log2(size))) + 1):
        wider = np.minimum(reach @ reach, 1.0)
        if np.array_equal(wider, reach):
            break
        reach = wider
    first = np.argmax(reach, axis=1)                      # the smallest node reached
    return (np.cumsum(first == np.arange(size)) - 1)[first]


class _Stacks:
    """The subgames' matrices as (count, ...) stacks, and their Riccati residuals."""

    def __init__(self, game: LQGame, parts: Split):
        rows = parts.states
        pick = lambda M: M[..., rows[:, :, None], rows[:, None, :]]
        self.N, self.s = game.N, rows.shape[1]
        self.A = pick(game.A)                                            # (c, s, s)
        self.Q = pick(np.asarray(game.Q))                                # (N, c, s, s)
        self.S = pick(game.S)                  # S_j and S_ij are block diagonal too
        self.Sij = pick(game.Sij)                                        # (N, N, c, s, s)
        self.q_scale = game.q_scale
        self.eye = np.eye(self.s)

    def closed_loop_of(self, P):
        return self.A - (self.S @ P).sum(0)

    def residuals(self, P):
        """F_i of every subgame, (N, c, s, s); P is (N, c, s, s)."""
        G = self.closed_loop_of(P).mT[None] @ P
        return G + G.mT + self.Q + (P[None] @ self.Sij @ P[None]).sum(1)

    def relative(self, F):
        """Each subgame's largest residual entry relative to the whole game's |Q| scale."""
        return np.abs(F).max(axis=(0, 2, 3)) / self.q_scale


def _policy_evaluation(st: _Stacks, P):
    """Each player's cost under the gains K_j = R_jj^-1 B_j' P_j, (N, c, s, s), or None
    when some subgame's closed loop is not Hurwitz: X_i solves A_cl' X_i + X_i A_cl + Q_i
    + sum_j P_j S_ij P_j = 0 (K_j' R_ij K_j = P_j S_ij P_j), by its Kronecker form."""
    Acl = st.closed_loop_of(P)
    if np.max(np.linalg.eigvals(Acl).real) >= 0:
        return None
    N, c, s = P.shape[:3]
    L = (Acl.mT[:, :, None, :, None] * st.eye[None, None, :, None, :]
         + st.eye[None, :, None, :, None] * Acl.mT[:, None, :, None, :])
    W = st.Q + (P[None] @ st.Sij @ P[None]).sum(1)
    X = np.linalg.solve(L.reshape(c, s * s, s * s), -W.reshape(N, c, s * s).transpose(1, 2, 0))
    X = X.transpose(2, 0, 1).reshape(N, c, s, s)
    return 0.5 * (X + X.mT)


def _team_start(st: _Stacks):
    """analysis.lyapunov.team_start on every subgame at once: each player's cost under
    the team LQR (its Riccati solution X from the stable invariant subspace of the
    Hamiltonian; its gains are those of P_j = X for every j), and its residuals."""
    s = st.s
    w, V = np.linalg.eigh(st.Q.sum(0))
    floor = 1e-3 * max(1.0, float(np.max(np.abs(w))))
    Qt = (V * np.maximum(w, floor)[:, None, :]) @ V.mT
    H = np.empty((st.A.shape[0], 2 * s, 2 * s))
    H[:, :s, :s], H[:, :s, s:] = st.A, -st.S.sum(0)            # S_team = sum_j S_j
    H[:, s:, :s], H[:, s:, s:] = -Qt, -st.A.mT
    lam, U = np.linalg.eig(H)
    rows = np.arange(H.shape[0])[:, None]
    stable = np.argsort(lam.real, axis=1)[:, :s]
    if np.any(lam.real[rows, stable] >= 0):
        return None
    U = U[rows[:, :, None], np.arange(2 * s)[None, :, None], stable[:, None, :]]
    X = np.real(U[:, s:, :] @ np.linalg.inv(U[:, :s, :]))
    P = _policy_evaluation(st, np.broadcast_to(0.5 * (X + X.mT), (st.N,) + X.shape))
    if P is None:
        return None
    return P, st.residuals(P)


def _newton_step(st: _Stacks, P, F):
    """The Newton step D, (N, c, s, s), from the Jacobian of every subgame in vech
    coordinates (analysis.newton: block (i, k) is X -> M_ik'X + X M_ik, M_ii = A_cl and
    M_ik = S_ik P_k - S_k P_i)."""
    N, c, s = P.shape[:3]
    basis, upper, lower = _vech_maps(s)
    m = len(upper)
    M = st.Sij @ P[None] - st.S[None] @ P[:, None]                    # (N, N, c, s, s)
    M[np.arange(N), np.arange(N)] = st.closed_loop_of(P)
    J = (M.reshape(N, N, c, s * s) @ basis.T).reshape(N, N, c, m, m)
    J = J.transpose(2, 0, 3, 1, 4).reshape(c, N * m, N * m)
    rhs = -F.reshape(N, c, s * s)[:, :, upper].transpose(1, 0, 2).reshape(c, N * m, 1)
    d = np.linalg.solve(J, rhs).reshape(c, N, m).transpose(1, 0, 2)
    D = np.empty((N, c, s * s))
    D[:, :, upper] = D[:, :, lower] = d
    return D.reshape(N, c, s, s)


def _vech_maps(s):
    """analysis.newton's Lyapunov-operator basis as a dense matrix, and the vech indices."""
    if s not in _DENSE_BASIS:
        _DENSE_BASIS[s] = (sym_basis(s)[1].toarray(),) + vech_indices(s)
    return _DENSE_BASIS[s]


def _line_search(st, P, D, res, tol, tries=12):
    """Per subgame, P + s D with s halved while its residual does not fall."""
    step = np.ones(P.shape[1])
    for _ in range(tries):
        Pn = P + step[None, :, None, None] * D
        Fn = st.residuals(Pn)
        rn = st.relative(Fn)
        worse = ~(rn < res) & ~(res < 1e3 * tol)
        if not worse.any():
            break
        step = np.where(worse, 0.5 * step, step)
    return Pn, Fn, rn


def solve_subgames(game: LQGame, parts: Split, tol, max_iter, label):
    """Newton's method from the team start on every subgame at once; returns the whole
    game's P_i (block diagonal in `parts`) and the iterations, or raises
    SolverAttemptError."""
    st = _Stacks(game, parts)
    start = _team_start(st)
    if start is None:
        raise SolverAttemptError(f"{label}: the team LQR gains do not stabilise")
    P, F = start
    res = st.relative(F)
    floor = game.residual_floor(_assemble(game, parts, P))   # refreshed near it
    for it in range(1, max_iter + 1):
        try:
            D = _newton_step(st, P, F)
        except np.linalg.LinAlgError:
            raise SolverAttemptError(f"{label}: singular Newton system at iteration "
                                     f"{it}") from None
        P, F, res = _line_search(st, P, D, res, tol)
        worst = float(res.max())
        if not np.isfinite(worst) or worst > 1e12:
            raise SolverAttemptError(f"{label}: diverged at iteration {it}")
        if worst <= tol:
            return _assemble(game, parts, P), it
        if worst <= 1e3 * floor:
            whole = _assemble(game, parts, P)
            floor = game.residual_floor(whole)
            if worst <= floor:
                return whole, it
    raise SolverAttemptError(f"{label}: ran out of iterations ({max_iter}), relative "
                             f"residual {float(res.max()):.3g}")


def _assemble(game, parts, P):
    """The whole game's P_i from the subgames' blocks."""
    rows = parts.states
    whole = np.zeros((game.N, game.n, game.n))
    for i in range(game.N):
        whole[i][rows[:, :, None], rows[:, None, :]] = P[i]
    return list(whole)
