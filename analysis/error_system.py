"""The linear tracking-error system of spec section 2, eqs. (10)-(12)."""

from __future__ import annotations

import numpy as np

from baxter_nash.analysis.lq_game import GameSpecError


def alpha_matrix(alpha, n_joints):
    """alpha as an (n_joints, n_joints) symmetric positive definite matrix.

    alpha: a positive scalar, a vector of positive per-joint values (diagonal), or a
    symmetric positive definite matrix.
    """
    a = np.array(alpha, dtype=float)
    if a.ndim == 0:
        a = a * np.eye(n_joints)
    elif a.ndim == 1:
        if a.shape != (n_joints,):
            raise GameSpecError(f"alpha: vector of length {a.shape[0]}, expected {n_joints} "
                                "(one value per joint)")
        a = np.diag(a)
    elif a.shape != (n_joints, n_joints):
        raise GameSpecError(f"alpha: shape {a.shape}, expected a scalar, a length-{n_joints} "
                            f"vector or a {n_joints}x{n_joints} matrix")
    if not np.all(np.isfinite(a)):
        raise GameSpecError("alpha: has non-finite entries")
    if np.max(np.abs(a - a.T)) > 1e-12 * max(1.0, np.max(np.abs(a))):
        raise GameSpecError(f"alpha: not symmetric (largest asymmetry "
                            f"{np.max(np.abs(a - a.T)):.3g}); eq. (3) needs alpha symmetric "
                            "positive definite")
    lam = float(np.linalg.eigvalsh(a)[0])
    if not lam > 0:
        raise GameSpecError(f"alpha: not positive definite (smallest eigenvalue {lam:.4g}); "
                            "eq. (3) needs alpha > 0, e.g. alpha = 2.0")
    return 0.5 * (a + a.T)


def error_system(alpha, n_joints):
    """(A, B) of eqs. (10)-(12): A = [[-alpha, I], [-alpha^2, alpha]], B = [0; I]."""
    if not (isinstance(n_joints, (int, np.integer)) and n_joints > 0):
        raise GameSpecError(f"n_joints: must be a positive integer, got {n_joints!r}")
    a = alpha_matrix(alpha, n_joints)
    I = np.eye(n_joints)
    A = np.block([[-a, I], [-a @ a, a]])
    B = np.vstack([np.zeros((n_joints, n_joints)), I])
    return A, B


def integral_error_system(alpha, n_joints):
    """(A, B) of eqs. (10)-(12) augmented with z = integral of e1 (state [z; e1; e2]).

    z' = e1, so A_z = [[0, [I, 0]], [0, A]] and B_z = [0; B]: a constant model error,
    which enters e2' as a constant disturbance, is then rejected with no steady error.
    """
    A, B = error_system(alpha, n_joints)
    n = n_joints
    Az = np.zeros((3 * n, 3 * n))
    Az[:n, n:2 * n] = np.eye(n)
    Az[n:, n:] = A
    return Az, np.vstack([np.zeros((n, n)), B])
