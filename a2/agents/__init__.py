"""The three agents behind one interface the training loop uses.

``act(obs, goal, explore, rng)`` acts on ONE observation through the numpy path
(``explore`` = the active subgoal's exploration parameters, None for a test episode);
``update(batch)`` does one gradient step on a replay batch (numpy) and returns losses;
``update_normalizers(obs, goals)`` after each episode; ``state_dict``/``load_state_dict``
cover networks, optimisers and normalisers. All randomness of acting comes from the
loop's numpy generator; SAC's reparameterisation noise from its own torch.Generator.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from a2.normalizer import IdentityNormalizer, RunningNormalizer

GRID_AGENTS = ("dqn",)
ROBOT_AGENTS = ("ddpg", "sac")


class Agent:
    name = "base"
    discrete = False

    def __init__(self, obs_dim: int, goal_dim: int, cfg: Any, device: str = "cpu",
                 normalize: bool = True) -> None:
        self.obs_dim, self.goal_dim, self.cfg = int(obs_dim), int(goal_dim), cfg
        self.device = torch.device(device)
        self.in_dim = self.obs_dim + self.goal_dim
        if normalize:
            self.obs_norm = RunningNormalizer(obs_dim, cfg.norm_eps, cfg.norm_clip)
            self.goal_norm = RunningNormalizer(goal_dim, cfg.norm_eps, cfg.norm_clip)
        else:
            self.obs_norm, self.goal_norm = IdentityNormalizer(obs_dim), IdentityNormalizer(goal_dim)
        self.n_updates = 0

    # ---- inputs
    def _x(self, obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
        return np.concatenate([self.obs_norm.normalize(obs), self.goal_norm.normalize(goal)], axis=-1)

    def _t(self, a: np.ndarray) -> torch.Tensor:
        t = torch.from_numpy(np.ascontiguousarray(a))
        return t if self.device.type == "cpu" else t.to(self.device, non_blocking=True)

    def _batch(self, b: dict[str, np.ndarray]) -> tuple[torch.Tensor, ...]:
        g = self.goal_norm.normalize(b["goal"])
        x = np.concatenate([self.obs_norm.normalize(b["obs"]), g], axis=1)
        x2 = np.concatenate([self.obs_norm.normalize(b["next_obs"]), g], axis=1)
        return self._t(x), self._t(x2), self._t(b["action"]), self._t(b["reward"]), self._t(b["mask"])

    def update_normalizers(self, obs: np.ndarray, goals: np.ndarray) -> None:
        self.obs_norm.update(obs)
        self.goal_norm.update(goals)

    def target(self, r: torch.Tensor, mask: torch.Tensor, next_v: torch.Tensor) -> torch.Tensor:
        """Clipped TD target r + gamma * mask * V(s'), clipped to [low, high]."""
        c = self.cfg
        return (r + c.gamma * mask * next_v).clamp_(c.target_clip_low, c.target_clip_high)

    # ---- interface
    def act(self, obs: np.ndarray, goal: np.ndarray, explore: dict | None, rng: np.random.Generator):
        raise NotImplementedError

    def update(self, batch: dict[str, np.ndarray]) -> dict[str, float]:
        raise NotImplementedError

    def sync_acting(self) -> None:
        """Refresh the numpy acting weights (a no-op on CPU where they are views)."""
        if self.device.type != "cpu":
            for m in self._numpy_nets():
                m.refresh()

    def refresh_views(self) -> None:
        for m in self._numpy_nets():
            m.refresh()

    def _numpy_nets(self) -> list:
        return []

    def modules(self) -> dict[str, torch.nn.Module]:
        raise NotImplementedError

    def optimizers(self) -> dict[str, torch.optim.Optimizer]:
        raise NotImplementedError

    def state_dict(self) -> dict[str, Any]:
        return {
            "modules": {k: m.state_dict() for k, m in self.modules().items()},
            "optim": {k: o.state_dict() for k, o in self.optimizers().items()},
            "obs_norm": self.obs_norm.state_dict(), "goal_norm": self.goal_norm.state_dict(),
            "n_updates": self.n_updates, "extra": self._extra_state(),
        }

    def load_state_dict(self, s: dict[str, Any]) -> None:
        for k, m in self.modules().items():
            m.load_state_dict(s["modules"][k])
        for k, o in self.optimizers().items():
            o.load_state_dict(s["optim"][k])
        self.obs_norm.load_state_dict(s["obs_norm"])
        self.goal_norm.load_state_dict(s["goal_norm"])
        self.n_updates = int(s["n_updates"])
        self._load_extra(s["extra"])
        self.refresh_views()

    def _extra_state(self) -> dict:
        return {}

    def _load_extra(self, s: dict) -> None:
        pass


def make_agent(name: str, obs_dim: int, goal_dim: int, action_space, cfg, device: str = "cpu",
               seed: int = 0) -> Agent:
    if name == "dqn":
        from a2.agents.dqn import DQNAgent
        return DQNAgent(obs_dim, goal_dim, int(action_space.n), cfg, device)
    if name == "ddpg":
        from a2.agents.ddpg import DDPGAgent
        return DDPGAgent(obs_dim, goal_dim, int(np.prod(action_space.shape)), cfg, device)
    if name == "sac":
        from a2.agents.sac import SACAgent
        return SACAgent(obs_dim, goal_dim, int(np.prod(action_space.shape)), cfg, device, seed)
    raise ValueError(f"unknown agent {name!r}; choose one of: dqn, ddpg, sac")
