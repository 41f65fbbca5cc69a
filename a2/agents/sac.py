"""SAC: tanh-squashed Gaussian actor, twin critics + targets, learned temperature alpha.

Critics update every step; actor, alpha and the target critics every
``delayed_every``-th step. AE (Eq. 3) scales the policy std when collecting only;
tests act with tanh(mean).
"""

from __future__ import annotations

import copy

import numpy as np
import torch

from a2.agents import Agent
from a2.nets import GaussianActor, NumpyMLP, TwinCritic, polyak_update


class SACAgent(Agent):
    name = "sac"

    def __init__(self, obs_dim: int, goal_dim: int, act_dim: int, cfg, device: str = "cpu",
                 seed: int = 0) -> None:
        super().__init__(obs_dim, goal_dim, cfg, device, normalize=True)
        self.gen = torch.Generator(device=self.device)
        self.gen.manual_seed(int(seed))
        self.act_dim = int(act_dim)
        h = tuple(cfg.hidden)
        self.actor = GaussianActor(self.in_dim, h, self.act_dim, cfg.log_std_min, cfg.log_std_max).to(self.device)
        self.critic = TwinCritic(self.in_dim + self.act_dim, h).to(self.device)
        self.critic_targ = copy.deepcopy(self.critic).requires_grad_(False)
        self.log_alpha = torch.tensor(float(np.log(cfg.alpha_init)), device=self.device, requires_grad=True)
        self.target_entropy = cfg.target_entropy_per_dim * self.act_dim
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=cfg.lr)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=cfg.lr)
        self.alpha_opt = torch.optim.Adam([self.log_alpha], lr=cfg.lr)
        self._last_actor_loss = float("nan")
        self.refresh_views()

    @property
    def alpha(self) -> float:
        return float(self.log_alpha.detach().exp())

    def refresh_views(self) -> None:
        self.np_actor = NumpyMLP(self.actor.net)

    def _numpy_nets(self) -> list:
        return [self.np_actor]

    def modules(self):
        return {"actor": self.actor, "critic": self.critic, "critic_targ": self.critic_targ}

    def optimizers(self):
        return {"actor": self.actor_opt, "critic": self.critic_opt, "alpha": self.alpha_opt}

    def _extra_state(self):
        return {"log_alpha": self.log_alpha.detach().cpu().clone(), "gen": self.gen.get_state()}

    def _load_extra(self, s):
        with torch.no_grad():
            self.log_alpha.copy_(s["log_alpha"])
        self.gen.set_state(s["gen"].cpu())

    def act(self, obs, goal, explore, rng):
        out = self.np_actor(self._x(obs, goal))
        mean = out[: self.act_dim]
        if explore is None:
            return np.tanh(mean).astype(np.float32)
        log_std = np.clip(out[self.act_dim:], self.cfg.log_std_min, self.cfg.log_std_max)
        std = np.exp(log_std) * explore["std_scale"]
        return np.tanh(mean + std * rng.normal(0.0, 1.0, self.act_dim)).astype(np.float32)

    def update(self, batch):
        x, x2, a, r, mask = self._batch(batch)
        alpha = self.log_alpha.detach().exp()
        with torch.no_grad():
            a2, logp2 = self.actor.sample(x2, self.gen)
            q1t, q2t = self.critic_targ(torch.cat([x2, a2], dim=1))
            y = self.target(r, mask, torch.minimum(q1t, q2t) - alpha * logp2)
        q1, q2 = self.critic(torch.cat([x, a], dim=1))
        loss_c = (q1 - y).pow(2).mean() + (q2 - y).pow(2).mean()
        self.critic_opt.zero_grad(set_to_none=True)
        loss_c.backward()
        self.critic_opt.step()
        self.n_updates += 1

        out = {"loss_critic": float(loss_c.detach())}
        if self.n_updates % self.cfg.delayed_every == 0:
            self.critic.requires_grad_(False)
            pa, logp = self.actor.sample(x, self.gen)
            q1p, q2p = self.critic(torch.cat([x, pa], dim=1))
            loss_a = (alpha * logp - torch.minimum(q1p, q2p)).mean()
            self.actor_opt.zero_grad(set_to_none=True)
            loss_a.backward()
            self.actor_opt.step()
            self.critic.requires_grad_(True)

            loss_alpha = -(self.log_alpha * (logp.detach() + self.target_entropy)).mean()
            self.alpha_opt.zero_grad(set_to_none=True)
            loss_alpha.backward()
            self.alpha_opt.step()
            polyak_update(self.critic_targ, self.critic, self.cfg.polyak)
            self._last_actor_loss = float(loss_a.detach())
            out["loss_actor"] = self._last_actor_loss
        return out
