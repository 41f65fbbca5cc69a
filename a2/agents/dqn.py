"""DQN: epsilon-greedy over a Q(s, g) network (64-128-64), Huber loss, polyak target.

As released, the agent acts (train and test) with the *target* network.
"""

from __future__ import annotations

import copy

import numpy as np
import torch
from torch import nn

from a2.agents import Agent
from a2.nets import MLP, NumpyMLP, polyak_update


class DQNAgent(Agent):
    name = "dqn"
    discrete = True

    def __init__(self, obs_dim: int, goal_dim: int, n_actions: int, cfg, device: str = "cpu") -> None:
        super().__init__(obs_dim, goal_dim, cfg, device, normalize=False)
        self.n_actions = int(n_actions)
        self.q = MLP(self.in_dim, tuple(cfg.hidden), self.n_actions).to(self.device)
        self.q_targ = copy.deepcopy(self.q).requires_grad_(False)
        self.opt = torch.optim.Adam(self.q.parameters(), lr=cfg.lr)
        self.refresh_views()

    def refresh_views(self) -> None:
        self.np_q = NumpyMLP(self.q_targ if self.cfg.act_with_target else self.q)

    def _numpy_nets(self) -> list:
        return [self.np_q]

    def modules(self):
        return {"q": self.q, "q_targ": self.q_targ}

    def optimizers(self):
        return {"q": self.opt}

    def greedy(self, obs: np.ndarray, goal: np.ndarray) -> int:
        return int(np.argmax(self.np_q(self._x(obs, goal))))

    def act(self, obs, goal, explore, rng):
        if explore is not None and rng.random() < explore["eps"]:
            return int(rng.integers(self.n_actions))
        return self.greedy(obs, goal)

    def update(self, batch):
        x, x2, a, r, mask = self._batch(batch)
        with torch.no_grad():
            y = self.target(r, mask, self.q_targ(x2).max(dim=1).values)
        q = self.q(x).gather(1, a.long().view(-1, 1)).squeeze(1)
        loss = nn.functional.smooth_l1_loss(q, y)
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        self.opt.step()
        polyak_update(self.q_targ, self.q, self.cfg.polyak)
        self.n_updates += 1
        return {"loss_critic": float(loss.detach())}
