"""LQGame validation and the error system of eqs. (10)-(12)."""


import numpy as np
import pytest

from baxter_nash import analysis as an


def good(n=2):
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = [np.array([[0.0], [1.0]]), np.array([[0.0], [1.0]])]
    Q = [np.eye(2), 2 * np.eye(2)]
    R = [[[[1.0]], [[0.1]]], [[[0.2]], [[2.0]]]]
    return A, B, Q, R


def test_valid_game_builds():
    g = an.LQGame(*good())
    assert g.n == 2 and g.N == 2
    np.testing.assert_allclose(g.S[0], [[0, 0], [0, 1.0]])
    np.testing.assert_allclose(g.Sij[0][1], [[0, 0], [0, 0.1 / 4.0]])


@pytest.mark.parametrize("mutate, match", [
    (lambda A, B, Q, R: (np.ones((2, 3)), B, Q, R), r"A: shape \(2, 3\) is not square"),
    (lambda A, B, Q, R: (A, np.ones((2, 1)), Q, R), "B: got one matrix"),
    (lambda A, B, Q, R: (A, [B[0], np.ones((3, 1))], Q, R), r"B\[1\]: has 3 rows"),
    (lambda A, B, Q, R: (A, B, [Q[0]], R), "Q: expected a list of N = 2"),
    (lambda A, B, Q, R: (A, B, [Q[0], np.eye(3)], R), r"Q\[1\]: shape \(3, 3\)"),
    (lambda A, B, Q, R: (A, B, [np.array([[1.0, np.nan], [np.nan, 1]]), Q[1]], R),
     r"Q\[0\]: entry \(0, 1\) is nan"),
    (lambda A, B, Q, R: (A, B, [np.array([[1.0, 0.3], [0.0, 1]]), Q[1]], R),
     r"Q\[0\]: not symmetric \(largest .* = 0.3\)"),
    (lambda A, B, Q, R: (A, B, Q, [[R[0][0], [[1.0, 0], [0, 1]]], R[1]]),
     r"R\[0\]\[1\]: shape \(2, 2\), expected \(1, 1\)"),
    (lambda A, B, Q, R: (A, B, Q, [[[[0.0]], R[0][1]], R[1]]),
     r"R\[0\]\[0\]: must be positive definite"),
    (lambda A, B, Q, R: (A, B, Q, [R[0]]), "R: expected a nested list of 2 x 2 entries"),
    (lambda A, B, Q, R: (A, B, [-np.eye(2), Q[1]], R),
     r"Q\[0\]: not positive semi-definite \(smallest eigenvalue -1\).*allow_indefinite=True"),
    (lambda A, B, Q, R: (A, B, Q, [[R[0][0], [[-0.5]]], R[1]]),
     r"R\[0\]\[1\]: not positive semi-definite"),
    (lambda A, B, Q, R: (np.diag([1.0, 2.0]), [np.array([[1.0], [0]])] * 2, Q, R),
     r"not stabilisable; the modes 2\+0j"),
])
def test_bad_games_name_the_matrix(mutate, match):
    with pytest.raises(an.GameSpecError, match=match):
        an.LQGame(*mutate(*good()))


def test_indefinite_accepted_with_warning_listing_each():
    A, B, Q, R = good()
    with pytest.warns(an.IndefiniteWeightWarning, match=r"Q\[1\] has smallest eigenvalue -3"):
        g = an.LQGame(A, B, [Q[0], -3 * np.eye(2)], R, allow_indefinite=True)
    assert g.indefinite == {"Q[1]": pytest.approx(-3.0)}


def test_error_system_matches_eqs_10_12():
    A, B = an.error_system(2.0, 7)
    I = np.eye(7)
    np.testing.assert_array_equal(A[:7, :7], -2 * I)
    np.testing.assert_array_equal(A[:7, 7:], I)
    np.testing.assert_array_equal(A[7:, :7], -4 * I)
    np.testing.assert_array_equal(A[7:, 7:], 2 * I)
    np.testing.assert_array_equal(B, np.vstack([0 * I, I]))
    # A is nilpotent for scalar alpha: all eigenvalues at zero.
    assert np.max(np.abs(np.linalg.matrix_power(A, 2))) == 0.0
    a = np.diag([1.0, 2, 3, 4, 5, 6, 7])
    A2, _ = an.error_system(np.arange(1.0, 8.0), 7)
    np.testing.assert_array_equal(A2[7:, :7], -a @ a)
    M = np.array([[2.0, 0.5], [0.5, 1.0]])
    A3, B3 = an.error_system(M, n_joints=2)
    np.testing.assert_allclose(A3[2:, :2], -M @ M)
    # e1' = e2 - alpha e1 and e2' = alpha e2 - alpha^2 e1 + u: check on a trajectory
    # e1(t) = sin t, u chosen so that the relations hold.
    t = 0.3
    e1, e1d, e1dd = np.sin(t) * np.ones(2), np.cos(t) * np.ones(2), -np.sin(t) * np.ones(2)
    e2 = e1d + M @ e1
    u = (e1dd + M @ e1d) - (M @ e2 - M @ M @ e1)
    de = A3 @ np.concatenate([e1, e2]) + B3 @ u
    np.testing.assert_allclose(de, np.concatenate([e1d, e1dd + M @ e1d]))


@pytest.mark.parametrize("alpha, match", [
    (-1.0, "alpha: not positive definite"),
    (np.ones(3), "alpha: vector of length 3, expected 7"),
    (np.array([[1.0, 2.0], [0.0, 1.0]]), r"alpha: shape \(2, 2\)"),
    (np.diag([1.0, 1, 1, 1, 1, 1, 0]), "alpha: not positive definite"),
    (np.triu(np.ones((7, 7))), "alpha: not symmetric"),
])
def test_error_system_bad_alpha(alpha, match):
    with pytest.raises(an.GameSpecError, match=match):
        an.error_system(alpha, 7)
