"""DDPG with twin critics: the min of the two (target) critics in the TD target *and* in the
actor's loss, as released.

The actor loss matters: trained on the first critic alone, the actor of our ChestPush
saturated (its tanh pre-activations beyond +-3 for about 45% of actions within 160
episodes) and drove the gripper into the workspace corners, so no subgoal was ever
reached; with the min of both critics the door-opening subgoal reached 0.85 in the same
budget (the measurement is in README "Differences from the original release"; the rule is
the "actor loss" row of docs/method.md section 5).

Exploration is epsilon-Gaussian: with probability eps a uniform action in [-1, 1],
otherwise actor action + N(0, sigma), clipped; Eq. 2 scales both with adaptive
exploration. Tests use the target actor (as released).
"""

from __future__ import annotations

import copy

import numpy as np
import torch

from a2.agents import Agent
from a2.explore import eq2_ddpg_eps_sigma
from a2.nets import NumpyStackedMLP, StackedMLP, StackedTwinCritic, adam, polyak_update


class DDPGAgent(Agent):
    name = "ddpg"
    loss_columns = ("loss_critic", "loss_actor")

    def __init__(self, obs_dim: int, goal_dim: int, act_dim: int, cfg, seeds, device: str = "cpu") -> None:
        super().__init__(obs_dim, goal_dim, cfg, seeds, device, normalize=True)
        self.act_dim = int(act_dim)
        h = tuple(cfg.hidden)
        self.actor = StackedMLP(self.init_gens, self.in_dim, h, self.act_dim, out_tanh=True).to(self.device)
        self.critic = StackedTwinCritic(self.init_gens, self.in_dim + self.act_dim, h).to(self.device)
        self.actor_targ = copy.deepcopy(self.actor).requires_grad_(False)
        self.critic_targ = copy.deepcopy(self.critic).requires_grad_(False)
        self.actor_opt = adam(self.actor.parameters(), cfg.lr)
        self.critic_opt = adam(self.critic.parameters(), cfg.lr)
        self.refresh_views()

    def refresh_views(self) -> None:
        self.np_actor = NumpyStackedMLP(self.actor)
        self.np_actor_test = NumpyStackedMLP(self.actor_targ if self.cfg.test_with_target else self.actor)

    def _numpy_nets(self) -> list:
        return [self.np_actor, self.np_actor_test]

    def modules(self):
        return {"actor": self.actor, "critic": self.critic,
                "actor_targ": self.actor_targ, "critic_targ": self.critic_targ}

    def optimizers(self):
        return {"actor": self.actor_opt, "critic": self.critic_opt}

    def exploration(self, S, env_steps, n_subgoals):
        c = self.cfg
        if S is not None:
            eps, sigma = eq2_ddpg_eps_sigma(S, c.eps0, c.sigma0)
            return {"eps": eps, "sigma": sigma}
        return {"eps": np.full(n_subgoals, c.eps0), "sigma": np.full(n_subgoals, c.sigma0)}

    def act(self, obs, goal, runs, explore, rngs):
        x = self._x(obs, goal, runs)
        testing = all(p is None for p in explore)
        mu = (self.np_actor_test if testing else self.np_actor)(x, runs)
        out = []
        for i, (params, rng) in enumerate(zip(explore, rngs)):
            if params is None:
                out.append(mu[i].astype(np.float32))
            elif rng.random() < params["eps"]:
                out.append(rng.uniform(-1.0, 1.0, self.act_dim).astype(np.float32))
            else:
                a = mu[i] + rng.normal(0.0, 1.0, self.act_dim) * params["sigma"]
                out.append(np.clip(a, -1.0, 1.0).astype(np.float32))
        return out

    def update(self, batch):
        x, x2, a, r, mask = self._batch(batch)
        with torch.no_grad():
            q1t, q2t = self.critic_targ(torch.cat([x2, self.actor_targ(x2)], dim=2))
            y = self.target(r, mask, torch.minimum(q1t, q2t))
        q1, q2 = self.critic(torch.cat([x, a], dim=2))
        loss_c = (q1 - y).pow(2).mean(dim=1) + (q2 - y).pow(2).mean(dim=1)
        self.critic_opt.zero_grad(set_to_none=True)
        loss_c.sum().backward()
        self.critic_opt.step()

        self.critic.requires_grad_(False)
        loss_a = self.actor_loss(x)
        self.actor_opt.zero_grad(set_to_none=True)
        loss_a.sum().backward()
        self.actor_opt.step()
        self.critic.requires_grad_(True)

        polyak_update(self.critic_targ, self.critic, self.cfg.polyak)
        polyak_update(self.actor_targ, self.actor, self.cfg.polyak)
        self.n_updates += 1
        return {"loss_critic": loss_c.detach().cpu().numpy().astype(np.float64),
                "loss_actor": loss_a.detach().cpu().numpy().astype(np.float64)}

    def actor_loss(self, x: torch.Tensor) -> torch.Tensor:
        """Per run ``(R,)``: minus the batch mean of min(Q1, Q2) at the actor's actions."""
        q1, q2 = self.critic(torch.cat([x, self.actor(x)], dim=2))
        return -torch.minimum(q1, q2).mean(dim=1)
