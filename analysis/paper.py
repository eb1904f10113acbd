"""The paper's weights (spec section 4), verbatim, and the choices it leaves open.

Every matrix here is for the paper's seven joints. Each open choice is made once, here;
`diagrams.run.departures` reports them in plain words for the game actually run.
"""

from __future__ import annotations

import numpy as np

N_JOINTS = 7

# Spec section 4, verbatim.
Q11 = np.diag([7.0, 9.0, 7.0, 10.0, 5.0, 8.0, 5.0])
Q12 = 6.0 * np.eye(N_JOINTS)
Q22 = 0.5 * Q11
L11 = np.diag([7.0, 9.0, 70.0, 15.0, 25.0, 80.0, 25.0])
L12_PRINTED = -6.0 * np.eye(N_JOINTS)
L21_PRINTED = 10.0 * np.eye(N_JOINTS)
R11 = 10.0 * np.eye(N_JOINTS)
R12 = 1.0 * np.eye(N_JOINTS)
R21 = 1.0 * np.eye(N_JOINTS)
R22 = 7.5 * np.eye(N_JOINTS)

# The paper's open choices, made here:
# L12: e'Le only sees the symmetric part of L, so the printed L12 = -6I and L21 = 10I
#   enter the cost as their average, (L12 + L21')/2 = 2I.
L12 = 0.5 * (L12_PRINTED + L21_PRINTED.T)
# L22: not given; by analogy with Q22 = 0.5 Q11.
L22 = 0.5 * L11
# alpha: not given; chosen by `analysis.alpha_choice.choose_alpha` for the default game
# (tracking speed against the arm's effort limits; tests/test_paper.py re-derives it).
ALPHA = 1.0
# The default game's Q: the paper's Q with each joint's 2x2 block [[Q11_k, 6],
# [6, 0.5 Q11_k]] replaced by its nearest matrix (Frobenius norm) whose eigenvalues
# are at least Q_FLOOR, i.e. its eigenvalues clipped from below.
Q_FLOOR = 0.1


def paper_Q():
    return np.block([[Q11, Q12], [Q12.T, Q22]])


def paper_L():
    return np.block([[L11, L12], [L12.T, L22]])


def paper_R():
    """R[i][j], player i's weight on u_j."""
    return [[R11, R12], [R21, R22]]


def joint_blocks(Q, n=N_JOINTS):
    """The 2x2 blocks [[Q_kk, Q_k(n+k)], [., Q_(n+k)(n+k)]] of each joint k, as (n, 2, 2)."""
    idx = [[k, n + k] for k in range(n)]
    return np.array([Q[np.ix_(i, i)] for i in idx])


def indefinite_joints(Q, n=N_JOINTS):
    """Indices of the joints whose 2x2 block of Q has a negative eigenvalue."""
    return [k for k, blk in enumerate(joint_blocks(Q, n)) if np.linalg.eigvalsh(blk)[0] < 0]


def floor_joint_blocks(Q, floor, n=N_JOINTS):
    """Q with each joint's 2x2 block's eigenvalues clipped from below at `floor`."""
    out = np.array(Q, dtype=float)
    for k in range(n):
        idx = [k, n + k]
        w, V = np.linalg.eigh(out[np.ix_(idx, idx)])
        out[np.ix_(idx, idx)] = (V * np.maximum(w, floor)) @ V.T
    return out


def block_weights(q11=None, l11=None):
    """(Q, L) in the paper's block form (15) on per-joint diagonals q11 and l11 (the
    paper's Q11 and L11 by default): Q12 = 6 I, Q22 = 0.5 Q11, L12 = 2 I (the printed
    L12, L21 symmetrised), L22 = 0.5 L11, as many joints as the diagonals have."""
    q11 = np.diag(Q11) if q11 is None else np.asarray(q11, dtype=float)
    l11 = np.diag(L11) if l11 is None else np.asarray(l11, dtype=float)
    if q11.shape != l11.shape:
        raise ValueError(f"q11, l11: {q11.size} and {l11.size} joints; give one per joint each")
    I = np.eye(q11.size)
    Q = np.block([[np.diag(q11), Q12[0, 0] * I], [Q12[0, 0] * I, 0.5 * np.diag(q11)]])
    L = np.block([[np.diag(l11), L12[0, 0] * I], [L12[0, 0] * I, 0.5 * np.diag(l11)]])
    return Q, L


def scalar_R(n):
    """The paper's R_ij = r_ij I on n joints."""
    I = np.eye(n)
    return [[R11[0, 0] * I, R12[0, 0] * I], [R21[0, 0] * I, R22[0, 0] * I]]


def default_Q():
    return floor_joint_blocks(paper_Q(), Q_FLOOR)
