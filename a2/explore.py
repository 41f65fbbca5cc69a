"""Adaptive exploration (AE): the paper's Eqs. 1-4, each in one named function.

``S`` is the vector of per-subgoal success rates (polyak-averaged, Eq. 4), ``S_0 = 0``.
The subgoal that is active when acting picks its entry; an episode without a
demonstration acts on the final goal, i.e. the last entry.
"""

from __future__ import annotations

import math
from typing import Callable, Optional

import numpy as np


def eq1_dqn_epsilon(S: np.ndarray, eps_start: float = 1.0, eps_end: float = 0.05) -> np.ndarray:
    """Eq. 1 (DQN, epsilon-greedy): eps_i = eps_end + (eps_start - eps_end) * (1 - S_i)."""
    return eps_end + (eps_start - eps_end) * (1.0 - np.asarray(S, dtype=np.float64))


def dqn_epsilon_decay(n_steps: int, eps_start: float = 1.0, eps_end: float = 0.05,
                      beta: float = 5e5) -> float:
    """DQN without AE: eps = eps_end + (eps_start - eps_end) * exp(-n / beta), n = env steps so far."""
    return eps_end + (eps_start - eps_end) * math.exp(-float(n_steps) / beta)


def eq2_ddpg_eps_sigma(S: np.ndarray, eps0: float = 0.2, sigma0: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 2 (DDPG, epsilon-Gaussian): eps_i = eps0 (1 - S_i), sigma_i = sigma0 (1 - S_i)."""
    one_minus = 1.0 - np.asarray(S, dtype=np.float64)
    return eps0 * one_minus, sigma0 * one_minus


def eq3_sac_std_scale(S: np.ndarray) -> np.ndarray:
    """Eq. 3 (SAC): the learnt policy std (sigma_0) is multiplied by (1 - S_i) when collecting."""
    return 1.0 - np.asarray(S, dtype=np.float64)


def eq4_polyak_success(S_prev: np.ndarray, S_new: np.ndarray, tau: float) -> np.ndarray:
    """Eq. 4: S_m = (1 - tau_S) S_{m-1} + tau_S S_new (tau_S = 1: no averaging)."""
    return (1.0 - tau) * np.asarray(S_prev, dtype=np.float64) + tau * np.asarray(S_new, dtype=np.float64)


ExplorationFn = Callable[[Optional[np.ndarray], int, int], dict]
"""``(S or None, env_steps, n_subgoals) -> {name: per-subgoal vector}``: the agent's rule
(``Agent.exploration``, which applies Eq. 1, 2 or 3). Given S, the result depends on S alone
(the equations do; ``AdaptiveExploration.for_subgoal`` keeps it for as long as S stays)."""


class AdaptiveExploration:
    """Per-subgoal success rates S of one run and the exploration parameters they select.

    ``tau=None`` switches AE off: the parameters are the agent's fixed / decaying
    defaults for every subgoal and ``S`` is never updated (reported as NaN).
    """

    def __init__(self, n_subgoals: int, tau: float | None, exploration: ExplorationFn) -> None:
        if tau is not None and not 0.0 < tau <= 1.0:
            raise ValueError(f"tau must be in (0, 1], got {tau}")
        self.n = int(n_subgoals)
        self.tau = tau
        self.exploration = exploration
        self.S = np.zeros(self.n, dtype=np.float64)
        self._chosen: dict[int, dict[str, float]] = {}
        """With AE on, ``for_subgoal``'s answers for the array ``_chosen_for`` (S when they were
        made): asked at every env step, they change only when S does (once an epoch)."""
        self._chosen_for: np.ndarray | None = None

    @property
    def enabled(self) -> bool:
        return self.tau is not None

    def update(self, S_new: np.ndarray) -> None:
        """Once per epoch, from the demonstration-guided test success rates (Eq. 4)."""
        if self.enabled:
            self.S = eq4_polyak_success(self.S, S_new, float(self.tau))

    def reported_S(self) -> np.ndarray:
        return self.S.copy() if self.enabled else np.full(self.n, np.nan)

    def params(self, env_steps: int) -> dict[str, np.ndarray]:
        """Every exploration parameter as a per-subgoal vector (the agent names them)."""
        return self.exploration(self.S if self.enabled else None, env_steps, self.n)

    def for_subgoal(self, i: int, env_steps: int) -> dict[str, float]:
        """The parameters the active subgoal ``i`` selects."""
        if not self.enabled:  # the agent's defaults may decay with env_steps
            return {k: float(v[i]) for k, v in self.params(env_steps).items()}
        if self._chosen_for is not self.S:  # S was replaced (Eq. 4, a checkpoint): forget
            self._chosen, self._chosen_for = {}, self.S
        if i not in self._chosen:
            self._chosen[i] = {k: float(v[i]) for k, v in self.params(env_steps).items()}
        return dict(self._chosen[i])

    def state_dict(self) -> dict:
        return {"S": self.S.copy(), "tau": self.tau}

    def load_state_dict(self, state: dict) -> None:
        self.S = np.asarray(state["S"], dtype=np.float64).copy()
