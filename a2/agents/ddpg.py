"""DDPG with twin critics (min of the two target critics in the TD target, as released).

Exploration is epsilon-Gaussian: with probability eps a uniform action in [-1, 1],
otherwise actor action + N(0, sigma), clipped. Tests use the target actor (as released).
"""

from __future__ import annotations

import copy

import numpy as np
import torch

from a2.agents import Agent
from a2.nets import MLP, NumpyMLP, TwinCritic, polyak_update


class DDPGAgent(Agent):
    name = "ddpg"

    def __init__(self, obs_dim: int, goal_dim: int, act_dim: int, cfg, device: str = "cpu") -> None:
        super().__init__(obs_dim, goal_dim, cfg, device, normalize=True)
        self.act_dim = int(act_dim)
        h = tuple(cfg.hidden)
        self.actor = MLP(self.in_dim, h, self.act_dim, out_tanh=True).to(self.device)
        self.critic = TwinCritic(self.in_dim + self.act_dim, h).to(self.device)
        self.actor_targ = copy.deepcopy(self.actor).requires_grad_(False)
        self.critic_targ = copy.deepcopy(self.critic).requires_grad_(False)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=cfg.lr)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=cfg.lr)
        self.refresh_views()

    def refresh_views(self) -> None:
        self.np_actor = NumpyMLP(self.actor)
        self.np_actor_test = NumpyMLP(self.actor_targ if self.cfg.test_with_target else self.actor)

    def _numpy_nets(self) -> list:
        return [self.np_actor, self.np_actor_test]

    def modules(self):
        return {"actor": self.actor, "critic": self.critic,
                "actor_targ": self.actor_targ, "critic_targ": self.critic_targ}

    def optimizers(self):
        return {"actor": self.actor_opt, "critic": self.critic_opt}

    def act(self, obs, goal, explore, rng):
        x = self._x(obs, goal)
        if explore is None:
            return self.np_actor_test(x).astype(np.float32)
        if rng.random() < explore["eps"]:
            return rng.uniform(-1.0, 1.0, self.act_dim).astype(np.float32)
        a = self.np_actor(x) + rng.normal(0.0, 1.0, self.act_dim) * explore["sigma"]
        return np.clip(a, -1.0, 1.0).astype(np.float32)

    def update(self, batch):
        x, x2, a, r, mask = self._batch(batch)
        with torch.no_grad():
            q1t, q2t = self.critic_targ(torch.cat([x2, self.actor_targ(x2)], dim=1))
            y = self.target(r, mask, torch.minimum(q1t, q2t))
        q1, q2 = self.critic(torch.cat([x, a], dim=1))
        loss_c = (q1 - y).pow(2).mean() + (q2 - y).pow(2).mean()
        self.critic_opt.zero_grad(set_to_none=True)
        loss_c.backward()
        self.critic_opt.step()

        self.critic.requires_grad_(False)
        loss_a = -self.critic.q1(torch.cat([x, self.actor(x)], dim=1)).mean()
        self.actor_opt.zero_grad(set_to_none=True)
        loss_a.backward()
        self.actor_opt.step()
        self.critic.requires_grad_(True)

        polyak_update(self.critic_targ, self.critic, self.cfg.polyak)
        polyak_update(self.actor_targ, self.actor, self.cfg.polyak)
        self.n_updates += 1
        return {"loss_critic": float(loss_c.detach()), "loss_actor": float(loss_a.detach())}
