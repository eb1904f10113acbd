"""NashIntegral designed for an uncertainty box, not at one point.

The design model of one corner of the box is the integral-augmented error system
(spec eqs. (10)-(12) with z = int e1, analysis.error_system.integral_error_system)
linearised along the desired trajectory with the true arm under the law (8) computed on
the nominal model:

    x' = A(t) x + B(t) sum_i u_i + B_d d(t),     x = [z; e1; e2],   u_i = -K_i x

A(t) carries the model error's state terms (the true arm's response to q and q' under
the law), B(t) = B_d G(t) the law's input-gain error G = -dq''/du (M_true^-1 M_nom for a
pure mass error), and d(t) the acceleration the law misses on the trajectory, split by
cause (the model error, the joints' Coulomb friction, the robot's gravity residual).
The response is the exact discretisation of each sample interval (A, B, d held), so
the initial error and each disturbance are propagated at once and added (the gravity
residual with either sign).

The delay margin of a corner is that of its held posture with the hardware's actuator
lag (first order) and velocity filter (first order) as states, and the loop's pure
delay swept (analysis.sampled.continuous_delay_margin).

Per joint, the design's weights lie on one path of stiffness levels: input weights
R_ij times s_j and integral weight w_j = c / s_j^2 for player 1 (half for the others,
as Q22 = Q11 / 2). `search_shape` starts every joint at the gentlest level and
stiffens, one level at a time, each joint whose own error misses a goal at some corner
(every joint while a corner is unstable), until every error goal holds, and then judges
the torque and the delay margin; a stiffened joint's torque over its goal, or the path's
end, stops it first. `choose_box_design` takes, over the shapes c, the design meeting
every goal with the largest delay margin.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from baxter_nash.analysis.coupled_riccati import solve_nash_care
from baxter_nash.analysis.games import integral_game
from baxter_nash.analysis.sampled import continuous_delay_margin
from baxter_nash.analysis.threads import small_matrices

# The path of stiffness levels: s = 10^(-k/4), k = 0 .. 24 (1 down to 1e-6).
LEVELS = tuple(10.0 ** (-k / 4.0) for k in range(25))
SHAPES = (0.03, 0.1, 0.3, 1.0, 3.0)      # c of w = c / s^2

# The shape of the default box's design (`baxter-nash design --config scenarios/design.yaml`;
# tests/test_design.py re-derives it); its per-joint levels are the arm's (an arm
# description's `integral_level`).
DEFAULT_SHAPE = 1.0


def design_of_levels(levels, shape=DEFAULT_SHAPE):
    """(r_scale, player 1's integral weight) per joint of stiffness levels k_j:
    s_j = LEVELS[k_j], w_j = shape / s_j^2."""
    r_scale = tuple(LEVELS[int(k)] for k in levels)
    return r_scale, tuple(shape / s ** 2 for s in r_scale)


@dataclass
class CornerModel:
    """One corner's design model, sampled along the trajectory (module docstring).

    times (k,); A (k, 3n, 3n); B (k, 3n, n); disturbances {cause: (k, n)} in rad/s^2;
    tau_ff (k, n) the law's torque on the trajectory; M_nom (k, n, n); x0 the initial
    error [z; e1; e2]; signed: the causes whose sign is unknown (both are checked)."""

    label: str
    times: np.ndarray
    A: np.ndarray
    B: np.ndarray
    disturbances: dict
    tau_ff: np.ndarray
    M_nom: np.ndarray
    x0: np.ndarray
    signed: tuple = ()


@dataclass
class Loop:
    """The hardware between law and arm for the delay margin: actuator_hz the torque's
    first-order bandwidth (0: none), filter_hz the velocity filter's (0: none),
    age_s the measurement's age, period_s the control period (its hold counts h/2)."""

    actuator_hz: float = 0.0
    filter_hz: float = 0.0
    age_s: float = 0.0
    period_s: float = 0.0


@dataclass
class Goals:
    """What every corner must meet. final_error_rad at the run's end; rms_rad after
    settle_s to the trajectory's end on every joint (with the twin's causes);
    torque_fraction of every effort limit; min_stable_command_latency_s: the largest
    stable command latency at least this."""

    final_error_rad: float
    rms_rad: float
    settle_s: float
    trajectory_end_s: float
    torque_fraction: float
    effort_limits: np.ndarray
    min_stable_command_latency_s: float


@dataclass
class Response:
    """A corner's closed loop, each part apart: states (k, 3n, 1 + m), the initial
    error's response first, then each cause's (in `causes` order)."""

    times: np.ndarray
    states: np.ndarray
    causes: list
    signed: tuple
    stable: bool

    def combined(self, causes):
        """e1 (k, n) for each sign choice of the signed causes, with the initial error and
        `causes` only, and those sign vectors."""
        n = self.states.shape[1] // 3
        pick = np.array([1.0] + [1.0 if c in causes else 0.0 for c in self.causes])
        signs = [pick * sg for sg in _sign_choices(self.causes, self.signed)]
        return [self.states[:, n:2 * n] @ sg for sg in signs], signs


@dataclass
class BoxDesign:
    """The design: per joint r_scale and integral weight (player 1), the shape c, its
    predicted figures per corner, its smallest delay margin, whether it meets every
    goal, and the rows of its search."""

    r_scale: list
    integral_weight: list
    shape: float
    corners: dict = field(default_factory=dict)
    largest_stable_command_latency_s: float = float("nan")
    meets: bool = False
    search: list = field(default_factory=list)


def weights_at(levels, shape):
    """(r_scale per joint, integral weight per joint) at per-joint stiffness levels."""
    s = np.array([LEVELS[k] for k in levels])
    return s, shape / s ** 2


def solve_at(base_game, alpha, r_scale, integral_weight):
    """(game, solution) of the integral-augmented game with per-joint weights."""
    weights = [integral_weight] + [0.5 * integral_weight] * (base_game.N - 1)
    game = integral_game(base_game, weights, alpha, r_scale=r_scale)
    return game, solve_nash_care(game)


@small_matrices
def response(corner: CornerModel, K):
    """The corner's closed loop under u = -K x (module docstring), each part apart (one
    matrix exponential per sample interval, reused while A, B and the interval hold)."""
    k, n3 = corner.A.shape[:2]
    n = n3 // 3
    causes = list(corner.disturbances)
    D = np.stack([corner.disturbances[c] for c in causes], axis=2)    # (k, n, m)
    X = np.zeros((n3, 1 + len(causes)))
    X[:, 0] = corner.x0
    states, stable = [X.copy()], True
    held = None                             # (interval, its length, Phi, Gamma)
    for i in range(k - 1):
        h = corner.times[i + 1] - corner.times[i]
        if held is None or not _same(corner, i, held[0], h, held[1]):
            A_cl = corner.A[i] - corner.B[i] @ K
            stable = stable and np.max(np.linalg.eigvals(A_cl).real) < 0
            held = (i, h, *_interval_map(A_cl, n, h))
        X = held[2] @ X
        X[:, 1:] += held[3] @ D[i]
        states.append(X.copy())
    S = np.array(states)
    return Response(corner.times, S, causes, tuple(corner.signed),
                    bool(stable and np.all(np.isfinite(S))))


def _interval_map(A_cl, n, h):
    """(Phi, Gamma): x(t + h) = Phi x(t) + Gamma d for d held over the interval, d
    entering e2' (the last n states)."""
    n3 = A_cl.shape[0]
    M = np.zeros((n3 + n, n3 + n))
    M[:n3, :n3] = A_cl
    M[2 * n:n3, n3:] = np.eye(n)
    E = sla.expm(M * h)
    return E[:n3, :n3], E[:n3, n3:]


def _same(corner, i, j, h, h_j):
    """Whether sample intervals i and j have the same A, B and length."""
    return (h == h_j and np.array_equal(corner.A[i], corner.A[j])
            and np.array_equal(corner.B[i], corner.B[j]))


def final_error(r: Response, causes):
    """Per joint, the worst |e1| at the last sample."""
    e1, _ = r.combined(causes)
    return np.max([np.abs(e[-1]) for e in e1], axis=0)


def rms_after_settling(r: Response, causes, start, end):
    """Per joint, the worst RMS of e1 over [start, end]."""
    e1, _ = r.combined(causes)
    window = (r.times >= start) & (r.times <= end)
    return np.sqrt(np.max([np.mean(e[window] ** 2, axis=0) for e in e1], axis=0))


def peak_torque(r: Response, corner: CornerModel, K, causes):
    """Per joint, the worst |tau| of the law: tau_ff + M_nom K x (eq. (8), u = -K x)."""
    _, signs = r.combined(causes)
    return np.max([np.max(np.abs(corner.tau_ff + np.einsum(
        "kij,kj->ki", corner.M_nom, (r.states @ sg) @ K.T)), axis=0) for sg in signs], axis=0)


def _sign_choices(causes, signed):
    """The combination vectors [1 (initial error); +-1 per cause] to check."""
    choices = [np.ones(1 + len(causes))]
    for j, c in enumerate(causes):
        if c in signed:
            choices += [v * np.where(np.arange(len(v)) == j + 1, -1.0, 1.0) for v in choices]
    return choices


def largest_stable_command_latency(corner: CornerModel, K, loop: Loop, alpha):
    """The largest stable command latency of the corner's held posture (its last sample)
    with the loop's actuator lag and velocity filter (module docstring), in s."""
    A, B = corner.A[-1], corner.B[-1]
    n = B.shape[1]
    velocity = np.zeros((n, A.shape[0]))           # e1' = e2 - alpha e1
    velocity[:, 2 * n:] = np.eye(n)
    velocity[:, n:2 * n] = -alpha * np.eye(n)
    A, B, Km = _lagged(A, B, K, loop.actuator_hz)
    A, B, Km = _filtered(A, B, Km, loop.filter_hz, velocity, K[:, 2 * n:])
    if np.max(np.linalg.eigvals(A - B @ Km).real) >= 0:
        return 0.0
    return float(continuous_delay_margin(A, B, Km) - loop.age_s - 0.5 * loop.period_s)


def _lagged(A, B, K, hz):
    """The loop with a first-order actuator lag of bandwidth hz between command and arm
    (unchanged for hz 0)."""
    if not hz:
        return A, B, K
    w, m, n = 2 * np.pi * hz, A.shape[0], B.shape[1]
    Aa = np.block([[A, B], [np.zeros((n, m)), -w * np.eye(n)]])
    Ba = np.vstack([np.zeros((m, n)), w * np.eye(n)])
    return Aa, Ba, np.hstack([K, np.zeros((n, n))])


def _filtered(A, B, K, hz, velocity, K_e2):
    """The loop whose measured e1' (velocity @ x, inside e2 = e1' + alpha e1) comes through a
    first-order filter of bandwidth hz: the filter's state replaces it in what K sees."""
    if not hz:
        return A, B, K
    w, m, n = 2 * np.pi * hz, A.shape[0], velocity.shape[0]
    V = np.zeros((n, m))
    V[:, :velocity.shape[1]] = velocity
    Aa = np.block([[A, np.zeros((m, n))], [w * V, -w * np.eye(n)]])
    Ba = np.vstack([B, np.zeros((n, B.shape[1]))])
    return Aa, Ba, np.hstack([K - K_e2 @ V, K_e2])


@dataclass
class Evaluation:
    """The predicted figures of one design over the corners: per corner, per joint."""

    stable: dict
    final_error: dict
    rms: dict
    torque_fraction: dict
    largest_stable_command_latency_s: dict = field(default_factory=dict)

    def worst(self, figure):
        return np.max(np.array(list(getattr(self, figure).values())), axis=0)


def evaluate(corners, K, goals: Goals, ideal=("model",)):
    """Every corner's response to the design K: final error with the ideal arm's causes
    (`ideal`), RMS after settling and torque with every cause."""
    ev = Evaluation({}, {}, {}, {})
    for c in corners:
        r = response(c, K)
        every = list(c.disturbances)
        ev.stable[c.label] = r.stable
        ev.final_error[c.label] = final_error(r, ideal)
        ev.rms[c.label] = rms_after_settling(r, every, goals.settle_s, goals.trajectory_end_s)
        ev.torque_fraction[c.label] = peak_torque(r, c, K, every) / goals.effort_limits
    return ev


def _misses(ev: Evaluation, goals: Goals):
    """Per joint, whether its error misses a goal at some corner (unstable: every joint)."""
    if not all(ev.stable.values()):
        return None
    return (ev.worst("final_error") > goals.final_error_rad) | (ev.worst("rms") > goals.rms_rad)


def design_at(base_game, alpha, levels, shape):
    r_scale, w = weights_at(levels, shape)
    game, sol = solve_at(base_game, alpha, r_scale, w)
    return r_scale, w, sum(sol.K)


def search_shape(base_game, alpha, corners, goals, loop, shape, step=1, start=0):
    """The per-joint stiffening search at one shape (module docstring): (BoxDesign, rows)."""
    n = base_game.n // 2
    levels = [start] * n
    rows = []
    while True:
        r_scale, w, K = design_at(base_game, alpha, levels, shape)
        ev = evaluate(corners, K, goals)
        miss = _misses(ev, goals)
        over = ev.worst("torque_fraction") > goals.torque_fraction
        rows.append(dict(shape=shape, levels=list(levels),
                         final_error=ev.worst("final_error").tolist(),
                         rms=ev.worst("rms").tolist(),
                         torque_fraction=ev.worst("torque_fraction").tolist(),
                         stable=all(ev.stable.values())))
        if miss is not None and not miss.any():
            margins = {c.label: largest_stable_command_latency(c, K, loop, alpha) for c in corners}
            ev.largest_stable_command_latency_s = margins
            meets = (not over.any()) and min(margins.values()) >= goals.min_stable_command_latency_s
            rows[-1].update(largest_stable_command_latency_s=min(margins.values()), meets=meets)
            return BoxDesign(r_scale.tolist(), w.tolist(), shape, _corner_rows(ev),
                             min(margins.values()), meets), rows
        stiffen = np.ones(n, dtype=bool) if miss is None else miss
        if (miss is not None and np.any(over & stiffen)) or any(levels[j] + step >= len(LEVELS)
                                         for j in np.nonzero(stiffen)[0]):
            return BoxDesign(r_scale.tolist(), w.tolist(), shape, _corner_rows(ev)), rows
        levels = [lv + step if s else lv for lv, s in zip(levels, stiffen)]


def _corner_rows(ev: Evaluation):
    return {label: dict(stable=ev.stable[label],
                        final_error_rad=ev.final_error[label].tolist(),
                        tracking_error_rms_after_settling_rad=ev.rms[label].tolist(),
                        peak_torque_fraction_of_limit=ev.torque_fraction[label].tolist(),
                        largest_stable_command_latency_s=ev.largest_stable_command_latency_s.get(label))
            for label in ev.stable}


def choose_box_design(base_game, alpha, corners, goals, loop, shapes=SHAPES, step=1):
    """Over the shapes, the design meeting every goal with the largest delay margin (or,
    when none meets them, the one with the largest margin, its `meets` False)."""
    designs, rows = [], []
    for c in shapes:
        d, r = search_shape(base_game, alpha, corners, goals, loop, c, step)
        designs.append(d)
        rows += r
    best = max(designs, key=lambda d: (d.meets, np.nan_to_num(
        d.largest_stable_command_latency_s, nan=-1.0)))
    best.search = rows
    return best
