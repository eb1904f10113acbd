"""The paper's controller: N feedback Nash players and the computed-torque law (8)."""


import math
import typing
from dataclasses import dataclass, field

import numpy as np

from baxter_nash import analysis as an
from baxter_nash import models
from baxter_nash.analysis import games, paper

from baxter_nash.diagrams.config.yaml_schema import ConfigError
from baxter_nash.diagrams.config.validators import check_number, fail
from baxter_nash.diagrams.controllers.base import SolvedGames
from baxter_nash.diagrams.controllers.feedback import GameController, add_game_controller

ALPHA_MAX = 25.0        # rad/s; larger alpha gives gains the integrator cannot follow


def validate_borrowed_game(game, prefix, who, n_joints, infinite_only=False):
    """Validate a Nash game whose weights another controller borrows: ConfigError when it
    asks for the Nash law's latency compensation, which `who` does not have, or (with
    infinite_only) for a finite horizon `who` cannot design for."""
    game.validate(prefix, n_joints)
    if game.latency_compensation:
        fail(f"{prefix}.latency_compensation", True,
              f"{who} uses only the game's weights and has no latency compensation; "
              "write false (or use !Nash {latency_compensation: true})")
    if infinite_only and game.horizon != "infinite":
        fail(f"{prefix}.horizon", game.horizon, f"{who} is an infinite-horizon design")


@dataclass
class GameWeights:
    """Two-player weights in the paper's block form (15), replacing the preset's.

    Per-joint diagonals of Q = [[Q11, Q12], [Q12, Q22]] and L = [[L11, L12], [L12, L22]],
    and scalars r11, r12, r21, r22 for R_ij = r_ij I. The defaults are the paper's
    (with L12 symmetrised, L22 = 0.5 L11; see diagrams.run.departures).
    """

    q11: list[float] = field(default_factory=lambda: np.diag(paper.Q11).tolist())
    q12: list[float] = field(default_factory=lambda: np.diag(paper.Q12).tolist())
    q22: list[float] = field(default_factory=lambda: np.diag(paper.Q22).tolist())
    l11: list[float] = field(default_factory=lambda: np.diag(paper.L11).tolist())
    l12: list[float] = field(default_factory=lambda: np.diag(paper.L12).tolist())
    l22: list[float] = field(default_factory=lambda: np.diag(paper.L22).tolist())
    r11: float = 10.0
    r12: float = 1.0
    r21: float = 1.0
    r22: float = 7.5
    allow_indefinite: bool = False   # accept an indefinite Q or L (as the paper's Q is)

    DIAGONALS = ("q11", "q12", "q22", "l11", "l12", "l22")

    def validate(self, prefix, n_joints):
        for name in self.DIAGONALS:
            v = getattr(self, name)
            if len(v) != n_joints or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                             and math.isfinite(x) for x in v):
                raise ConfigError(f"{prefix}.{name}: {v!r} is invalid; give {n_joints} finite "
                                  "per-joint values")
        for name in ("r11", "r12", "r21", "r22"):
            check_number(f"{prefix}.{name}", getattr(self, name))

    def matrices(self):
        """(Q, L, R) as arrays."""
        d = np.diag
        Q = np.block([[d(self.q11), d(self.q12)], [d(self.q12), d(self.q22)]])
        L = np.block([[d(self.l11), d(self.l12)], [d(self.l12), d(self.l22)]])
        I = np.eye(len(self.q11))
        R = [[self.r11 * I, self.r12 * I], [self.r21 * I, self.r22 * I]]
        return Q, L, R


def weights_message(msg, prefix="weights"):
    """A GameSpecError about a weights game, in the config's field names."""
    names = {"Q[0]": f"{prefix}.q11/q12/q22", "Q[1]": f"{prefix}.l11/l12/l22",
             "R[0][0]": f"{prefix}.r11", "R[0][1]": f"{prefix}.r12",
             "R[1][0]": f"{prefix}.r21", "R[1][1]": f"{prefix}.r22",
             "pass allow_indefinite=True": f"set {prefix}.allow_indefinite: true"}
    for k, v in names.items():
        msg = msg.replace(k, v)
    return msg


_SOLVED = SolvedGames()


@dataclass
class Nash(GameController):
    """The paper's feedback Nash law: u_i = -K_i e, tau = M (qdd_des - sum u_i) + C q' + g.

    preset: "paper" (verbatim weights, indefinite Q; Baxter's only) or "default" (PSD Q,
    on the arm's per-joint weights); unset: "paper" on Baxter, "default" on any other
    arm (the arm's own default weights); weights:
    custom two-player weights replacing the preset's; n_players: 2, or 3 with the
    default preset; horizon: "infinite" (constant K_i, coupled AREs) or "finite" (K_i(t)
    from the coupled DREs over the run); alpha: alpha = this times I (eq. (3));
    tolerance, max_iterations: the coupled-Riccati solver's relative residual target
    and iteration limit. latency_compensation: on a sampled, delayed robot, evaluate the
    desired trajectory ahead by the command latency and the state ahead by the whole
    loop delay, from the commands in flight (systems.StatePredictor).
    """

    preset: typing.Optional[str] = None
    weights: typing.Optional[GameWeights] = None
    n_players: int = 2
    horizon: str = "infinite"
    alpha: float = paper.ALPHA
    tolerance: float = 1e-12
    max_iterations: int = 100
    latency_compensation: bool = False

    def validate(self, prefix, n_joints):
        if self.preset is not None and self.preset not in games.PRESETS:
            fail(f"{prefix}.preset", self.preset, f"choose one of {', '.join(games.PRESETS)}")
        check_number(f"{prefix}.alpha", self.alpha, 0.0, ALPHA_MAX)
        check_number(f"{prefix}.n_players", self.n_players, 0, integer=True)
        if self.weights is not None and self.n_players != 2:
            fail(f"{prefix}.n_players", self.n_players, "custom weights are for two players")
        if self.weights is None and self.n_players not in (2, 3):
            fail(f"{prefix}.n_players", self.n_players, "the presets have 2 players, or 3 "
                  "with preset 'default'")
        if self.weights is None and self.n_players == 3 and self.preset == "paper":
            fail(f"{prefix}.n_players", self.n_players,
                  "3 players exist only for preset 'default'")
        if self.horizon not in ("infinite", "finite"):
            fail(f"{prefix}.horizon", self.horizon, "use 'infinite' or 'finite'")
        check_number(f"{prefix}.tolerance", self.tolerance, 0.0, 1e-3)
        check_number(f"{prefix}.max_iterations", self.max_iterations, 0, 10000, integer=True)
        if self.weights is not None:
            self.weights.validate(f"{prefix}.weights", n_joints)
        return self

    def preset_for(self, arm):
        """The preset this controller plays on `arm` (see the class docstring)."""
        return self.preset or ("paper" if arm.is_baxter else "default")

    def validate_arm(self, prefix, arm):
        """ConfigError when the settings do not fit `arm` (the paper's preset is Baxter's;
        3 players need the default preset)."""
        if self.weights is not None:
            return self
        preset = self.preset_for(arm)
        if preset == "paper" and not arm.is_baxter:
            fail(f"{prefix}.preset", preset, f"the paper's weights are Baxter's; on "
                 f"{arm.name} write preset: default (its own weights) or give weights")
        if self.n_players == 3 and preset != "default":
            fail(f"{prefix}.n_players", self.n_players, "3 players exist only for preset "
                 "'default'")
        return self

    def lq_game(self, prefix="controller", arm=models.BAXTER):
        """The LQGame of these settings on `arm` (weights in the config's names on error)."""
        if self.weights is None:
            self.validate_arm(prefix, arm)
            return games.preset_game(self.preset_for(arm), self.alpha, self.n_players,
                                     arm.q11, arm.l11, arm.q3)
        Q, L, R = self.weights.matrices()
        try:
            return games.game_from_weights([Q, L], R, self.alpha,
                                           allow_indefinite=self.weights.allow_indefinite)
        except an.GameSpecError as exc:
            raise ConfigError(weights_message(str(exc), f"{prefix}.weights")) from None

    def solve(self, duration, arm=models.BAXTER):
        """(LQ game, solution) on `arm`: constant gains, or the DRE's K_i(t) over
        [0, duration].

        Cached by the settings (bounded), so that rebuilding a loop does not solve again.
        """
        finite = self.horizon == "finite"

        def solve():
            game = self.lq_game(arm=arm)
            if finite:
                return game, an.solve_nash_dre(game, duration)
            return game, an.solve_nash_care(game, tol=self.tolerance,
                                            max_iter=self.max_iterations)
        key = (repr(self), arm.url, float(duration) if finite else None)
        return _SOLVED.get(key, solve)

    def add_to(self, builder, inputs):
        game, solution = self.solve(inputs.duration, inputs.arm)
        return add_game_controller(builder, inputs, game, solution, self.alpha,
                                   self.latency_compensation)

    def label(self):
        """"Nash" for the paper's game, else the preset or "custom weights" beside it."""
        if self.weights is not None:
            return "Nash (custom weights)"
        return "Nash" if self.preset in (None, "paper") else f"Nash ({self.preset})"

    def equivalent_pd(self, duration=None, arm=models.BAXTER):
        """Per-joint (kp, kd) of the summed gains: kp = K_a + K_b alpha, kd = K_b with
        sum_i K_i = [K_a, K_b] (the PD that tracks identically); ConfigError when the
        gains couple joints."""
        _, sol = self.solve(duration or 1.0, arm)
        if sol.time_varying:
            raise ConfigError("controller.matched.horizon: 'finite' has no constant "
                              "equivalent PD; use 'infinite'")
        K = sum(sol.K)
        n = K.shape[0]
        Ka, Kb = K[:, :n], K[:, n:]
        coupling = max(np.max(np.abs(Ka - np.diag(np.diag(Ka)))),
                       np.max(np.abs(Kb - np.diag(np.diag(Kb)))))
        if coupling > 1e-9 * max(1.0, np.max(np.abs(K))):
            raise ConfigError(f"controller.matched: the game's gains couple joints (largest "
                              f"off-diagonal {coupling:.3g}); a per-joint PD cannot match them")
        return np.diag(Ka) + np.diag(Kb) * self.alpha, np.diag(Kb)
