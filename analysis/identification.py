"""Identification of the twin's levels from a joint-state log, by least squares on the
inverse dynamics (pure numerics: the rigid-body terms come in as arrays).

Per joint k, with the measured joint torque tau_m (the series-elastic spring's, what
reaches the link), the arm's nominal rigid-body torque r = M(q) qdd + C(q, v) v and the
robot's own gravity model g_r (what it adds to every command):

    tau_m,k - d_k v_k = beta_k r_k + gamma g_r,k + Fc_k sign(v_k) + fv_k v_k + noise

beta_k absorbs the arm's inertial error, gamma = 1 / (1 + gravity_model_error) is the
true gravity over the robot's model (one scale for the arm: the model's masses are
off by one factor), Fc_k and fv_k the Coulomb and viscous friction beyond the known
damping d_k. Left out of the fit:
- a joint's samples where it is slow (|v_k| below a threshold, where Coulomb friction
  is stiction), and a guard time either side;
- every joint's samples within the guard time of any joint's change of direction: the
  encoders sit behind the joints' play, so there a joint's reading stands still while
  its link moves, and its wrong acceleration reaches every joint's equation through the
  coupling M_kj (a bias of the shoulders' Coulomb levels otherwise);
- the log's first and last stretch, where the smoothing has no samples on one side.
The torque and the regressor are smoothed alike; the residuals are then correlated in
time, so the covariance is Newey-West's.

The command latency and the actuators' torque lag come from the commanded torque u:
the joint receives lag(u(t - L) + g_r(t)); for each whole shift L a first-order ARX fit
tau_m[t] = a tau_m[t-1] + b w[t], w = u[t - L] + g_r[t]; the shift of the least residual
is the latency (a second input term b1 w[t-1] would let the fit trade one period of
delay for it, so it enters only the lag's fit at that shift).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import binary_dilation, label
from scipy.signal import savgol_filter

Z95 = 1.959963984540054


def _window_length(period_s, window_s, order):
    """The odd number of samples spanning window_s (enough for the polynomial order)."""
    return max(order + 2, int(round(window_s / period_s)) | 1)


def savgol_smoother(period_s, window_s, order=3):
    """A zero-phase Savitzky-Golay smoothing along time (axis 0) over window_s."""
    w = _window_length(period_s, window_s, order)
    return lambda x: savgol_filter(x, w, order, axis=0)


def smoothed(t, q, window_s=0.1, order=3):
    """(q, v, qdd) of positions sampled at even times, by Savitzky-Golay smoothing and
    differentiation over window_s."""
    h = float(np.median(np.diff(t)))
    kw = dict(window_length=_window_length(h, window_s, order), polyorder=order, axis=0,
              delta=h)
    return (savgol_filter(q, deriv=0, **kw), savgol_filter(q, deriv=1, **kw),
            savgol_filter(q, deriv=2, **kw))


def newey_west(X, residual, groups, lags):
    """The Newey-West covariance of least-squares estimates with rows X and residuals,
    the scores summed within each time index `groups` (stacked joints), autocorrelated
    up to `lags` time steps (Bartlett weights)."""
    scores = X * residual[:, None]
    T = int(groups.max()) + 1
    S_t = np.zeros((T, X.shape[1]))
    np.add.at(S_t, groups, scores)
    S = S_t.T @ S_t
    for lag in range(1, lags + 1):
        G = S_t[lag:].T @ S_t[:-lag]
        S += (1.0 - lag / (lags + 1.0)) * (G + G.T)
    inv = np.linalg.inv(X.T @ X)
    return inv @ S @ inv


@dataclass
class FrictionGravityFit:
    coulomb_nm: np.ndarray            # Fc_k
    viscous_nms: np.ndarray           # fv_k
    inertia_scale: np.ndarray         # beta_k
    gravity_scale: float              # gamma
    covariance: np.ndarray            # of [Fc, fv, beta (per joint, interleaved), gamma]
    condition_number: float           # of the column-normalised regressor
    residual_rms_nm: float
    samples: int

    def std(self):
        return np.sqrt(np.diag(self.covariance))

    @property
    def gravity_model_error(self):
        """The robot's gravity model over the true gravity, less 1."""
        return 1.0 / self.gravity_scale - 1.0

    def intervals(self):
        """95 % intervals: {name: (low, high) arrays or floats}."""
        s = self.std()
        n = self.coulomb_nm.size
        fc, fv = s[0:3 * n:3], s[1:3 * n:3]
        g_err = s[-1] / self.gravity_scale**2            # delta method
        return dict(coulomb_nm=(self.coulomb_nm - Z95 * fc, self.coulomb_nm + Z95 * fc),
                    viscous_nms=(self.viscous_nms - Z95 * fv, self.viscous_nms + Z95 * fv),
                    gravity_model_error=(self.gravity_model_error - Z95 * g_err,
                                         self.gravity_model_error + Z95 * g_err))


def fitted_samples(v, min_speed, guard_steps, edge_steps):
    """(T, n) bool: per joint, the samples the fit uses (module docstring): faster than
    min_speed, guard_steps from any slower sample of the joint and from any joint's change
    of direction, and edge_steps from either end of the log."""
    T, n = v.shape
    slow = np.abs(v) <= min_speed
    turning = np.zeros(T, dtype=bool)
    for k in range(n):
        runs, count = label(slow[:, k])
        for i in range(1, count + 1):
            idx = np.flatnonzero(runs == i)
            start, stop = idx[0], idx[-1] + 1
            if start == 0 or stop == T or np.sign(v[start - 1, k]) != np.sign(v[stop, k]):
                turning[idx] = True
    near = np.ones((2 * guard_steps + 1, 1), dtype=bool)
    used = ~binary_dilation(slow, near) & ~binary_dilation(turning[:, None], near)
    used[:edge_steps] = used[T - edge_steps:] = False
    return used


def regressor(v, rigid, gravity, moving):
    """(X, row joint, row time): the stacked rows of every joint's moving samples,
    columns [Fc_k, fv_k, beta_k] per joint, then gamma."""
    T, n = v.shape
    columns = [np.sign(v), v, rigid, gravity]
    rows, joints, times = [], [], []
    for k in range(n):
        idx = np.nonzero(moving[:, k])[0]
        X = np.zeros((idx.size, 3 * n + 1))
        X[:, 3 * k] = columns[0][idx, k]
        X[:, 3 * k + 1] = columns[1][idx, k]
        X[:, 3 * k + 2] = columns[2][idx, k]
        X[:, -1] = columns[3][idx, k]
        rows.append(X)
        joints.append(np.full(idx.size, k))
        times.append(idx)
    return np.vstack(rows), np.concatenate(joints), np.concatenate(times)


def fit_friction_gravity(torque, v, rigid, gravity, damping, min_speed=0.05, guard_steps=0,
                         edge_steps=0, lags=100):
    """The least-squares fit of the module docstring. torque: measured joint torque
    (T, n); v: joint speeds; rigid: M qdd + C v of the nominal model; gravity: the
    robot's own gravity model; damping: the known joint damping (n,); guard_steps,
    edge_steps: `fitted_samples`. The torque and the signals come smoothed alike (the
    caller's one filter)."""
    moving = fitted_samples(v, min_speed, guard_steps, edge_steps)
    X, joint, time = regressor(v, rigid, gravity, moving)
    y = (torque - damping * v)[time, joint]
    scale = np.sqrt(np.sum(X**2, axis=0))
    if np.any(scale == 0.0):
        raise ValueError("a parameter has no data: some joint never moves faster than "
                         f"{min_speed} rad/s, or the gravity model is zero throughout")
    theta, *_ = np.linalg.lstsq(X, y, rcond=None)
    r = y - X @ theta
    cov = newey_west(X, r, time, lags)
    n = v.shape[1]
    return FrictionGravityFit(
        coulomb_nm=theta[0:3 * n:3], viscous_nms=theta[1:3 * n:3],
        inertia_scale=theta[2:3 * n:3], gravity_scale=float(theta[-1]), covariance=cov,
        condition_number=float(np.linalg.cond(X / scale)),
        residual_rms_nm=float(np.sqrt(np.mean(r**2))), samples=int(y.size))


@dataclass
class LatencyFit:
    periods: int                      # the shift L of the least residual
    lag_pole: float                   # a of the ARX fit
    residuals: np.ndarray             # SSE per shift 0..max
    period_s: float

    @property
    def latency_s(self):
        return self.periods * self.period_s

    @property
    def bandwidth_hz(self):
        """The first-order lag's bandwidth, a = exp(-2 pi f h) (inf: no lag)."""
        if self.lag_pole <= 0.0:
            return math.inf
        return -math.log(self.lag_pole) / (2.0 * math.pi * self.period_s)


def _arx(torque, command, gravity, L, valid, two_inputs):
    T = torque.shape[0]
    w = np.full_like(command, np.nan)
    w[L:] = command[:T - L] + gravity[L:]
    rows = np.arange(L + 1, T)
    rows = rows[valid[rows] & valid[rows - 1]]
    cols = [torque[rows - 1].ravel(), w[rows].ravel()]
    if two_inputs:
        cols.append(w[rows - 1].ravel())
    X, y = np.stack(cols, axis=1), torque[rows].ravel()
    theta, *_ = np.linalg.lstsq(X, y, rcond=None)
    return float(np.mean((y - X @ theta) ** 2)), float(theta[0])


def fit_latency(torque, command, gravity, period_s, max_periods=40, valid=None):
    """The command latency in whole periods and the torque lag (module docstring): the
    shift from the one-input fit, then the lag's pole from the two-input fit at that
    shift (a discretised lag averages over the step). valid: samples to use (e.g.
    unsaturated), default all."""
    valid = np.ones(torque.shape[0], dtype=bool) if valid is None else valid
    sse = np.array([_arx(torque, command, gravity, L, valid, False)[0]
                    for L in range(max_periods + 1)])
    best = int(np.argmin(sse))
    return LatencyFit(periods=best, lag_pole=_arx(torque, command, gravity, best, valid, True)[1],
                      residuals=sse, period_s=period_s)


def encoder_ticks(q, max_ticks=2**22):
    """Ticks per revolution of positions on an encoder grid (0: not on a grid): the grid
    step is the smallest change between samples, checked against every sample."""
    d = np.abs(np.diff(q, axis=0)).ravel()
    d = d[d > 1e-12]
    if not d.size:
        return 0
    ticks = int(round(2.0 * math.pi / d.min()))
    if ticks > max_ticks:
        return 0
    counts = q / (2.0 * math.pi / ticks)
    return ticks if np.max(np.abs(counts - np.round(counts))) < 1e-6 else 0


def position_noise(q, q_smooth, ticks):
    """The standard deviation of the position noise before quantisation: the residual
    about the smoothed positions less the quantisation's own variance (step^2 / 12)."""
    var = float(np.mean((q - q_smooth) ** 2))
    if ticks:
        var -= (2.0 * math.pi / ticks) ** 2 / 12.0
    return math.sqrt(max(var, 0.0))
