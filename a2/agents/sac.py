"""SAC: tanh-squashed Gaussian actor, twin critics + targets, learned temperature alpha.

Critics update every step; actor, alpha and the target critics every
``delayed_every``-th step. AE (Eq. 3) scales the policy std when collecting only;
tests act with tanh(mean). Each run has its own temperature and its own torch
generator for the reparameterisation noise (seeded with the run's seed).
"""

from __future__ import annotations

import copy

import numpy as np
import torch

from a2.agents import Agent
from a2.explore import eq3_sac_std_scale
from a2.nets import PAD, NumpyStackedMLP, StackedGaussianActor, StackedTwinCritic, adam, polyak_update


class SACAgent(Agent):
    name = "sac"
    loss_columns = ("loss_critic", "loss_actor")

    def __init__(self, obs_dim: int, goal_dim: int, act_dim: int, cfg, seeds, device: str = "cpu") -> None:
        super().__init__(obs_dim, goal_dim, cfg, seeds, device, normalize=True)
        self.gens = [torch.Generator(device=self.device).manual_seed(s) for s in self.seeds]
        self.act_dim = int(act_dim)
        h = tuple(cfg.hidden)
        self.actor = StackedGaussianActor(self.init_gens, self.in_dim, h, self.act_dim,
                                          cfg.log_std_min, cfg.log_std_max).to(self.device)
        self.critic = StackedTwinCritic(self.init_gens, self.in_dim + self.act_dim, h).to(self.device)
        self.critic_targ = copy.deepcopy(self.critic).requires_grad_(False)
        # (R, PAD): column 0 is each run's log temperature, the rest is padding (see a2.nets)
        self.log_alpha = torch.zeros((self.n_runs, PAD), device=self.device)
        self.log_alpha[:, 0] = float(np.log(cfg.alpha_init))
        self.log_alpha.requires_grad_(True)
        self.target_entropy = cfg.target_entropy_per_dim * self.act_dim
        self.actor_opt = adam(self.actor.parameters(), cfg.lr)
        self.critic_opt = adam(self.critic.parameters(), cfg.lr)
        self.alpha_opt = adam([self.log_alpha], cfg.lr)
        self.refresh_views()

    @property
    def alpha(self) -> np.ndarray:
        """Entropy temperature of every run, ``(R,)``."""
        return self.log_alpha.detach().exp()[:, 0].cpu().numpy().astype(np.float64)

    def refresh_views(self) -> None:
        self.np_actor = NumpyStackedMLP(self.actor.net)

    def _numpy_nets(self) -> list:
        return [self.np_actor]

    def modules(self):
        return {"actor": self.actor, "critic": self.critic, "critic_targ": self.critic_targ}

    def optimizers(self):
        return {"actor": self.actor_opt, "critic": self.critic_opt, "alpha": self.alpha_opt}

    def epoch_columns(self, r):
        return {"alpha": float(self.alpha[r])}

    def _extra_run_state(self, r):
        return {"log_alpha": self.log_alpha.detach()[r].cpu().clone(), "gen": self.gens[r].get_state()}

    def _load_extra_run_state(self, r, s):
        with torch.no_grad():
            self.log_alpha[r] = s["log_alpha"].to(self.device)
        self.gens[r].set_state(s["gen"].cpu())

    def exploration(self, S, env_steps, n_subgoals):
        return {"std_scale": eq3_sac_std_scale(S) if S is not None else np.ones(n_subgoals)}

    def act(self, obs, goal, runs, explore, rngs):
        out_all = self.np_actor(self._x(obs, goal, runs), runs)
        out = []
        for i, (params, rng) in enumerate(zip(explore, rngs)):
            mean = out_all[i, : self.act_dim]
            if params is None:
                out.append(np.tanh(mean).astype(np.float32))
                continue
            log_std = np.clip(out_all[i, self.act_dim:], self.cfg.log_std_min, self.cfg.log_std_max)
            std = np.exp(log_std) * params["std_scale"]
            out.append(np.tanh(mean + std * rng.normal(0.0, 1.0, self.act_dim)).astype(np.float32))
        return out

    def update(self, batch):
        x, x2, a, r, mask = self._batch(batch)
        alpha = self.log_alpha.detach().exp()[:, :1]
        with torch.no_grad():
            a2, logp2 = self.actor.sample(x2, self.gens)
            q1t, q2t = self.critic_targ(torch.cat([x2, a2], dim=2))
            y = self.target(r, mask, torch.minimum(q1t, q2t) - alpha * logp2)
        q1, q2 = self.critic(torch.cat([x, a], dim=2))
        loss_c = (q1 - y).pow(2).mean(dim=1) + (q2 - y).pow(2).mean(dim=1)
        self.critic_opt.zero_grad(set_to_none=True)
        loss_c.sum().backward()
        self.critic_opt.step()
        self.n_updates += 1

        out = {"loss_critic": loss_c.detach().cpu().numpy().astype(np.float64)}
        if self.n_updates % self.cfg.delayed_every == 0:
            out["loss_actor"] = self._update_actor_and_alpha(x, alpha)
            polyak_update(self.critic_targ, self.critic, self.cfg.polyak)
        return out

    def _update_actor_and_alpha(self, x: torch.Tensor, alpha: torch.Tensor) -> np.ndarray:
        self.critic.requires_grad_(False)
        pa, logp = self.actor.sample(x, self.gens)
        q1p, q2p = self.critic(torch.cat([x, pa], dim=2))
        loss_a = (alpha * logp - torch.minimum(q1p, q2p)).mean(dim=1)
        self.actor_opt.zero_grad(set_to_none=True)
        loss_a.sum().backward()
        self.actor_opt.step()
        self.critic.requires_grad_(True)

        loss_alpha = -(self.log_alpha[:, :1] * (logp.detach() + self.target_entropy)).mean(dim=1)
        self.alpha_opt.zero_grad(set_to_none=True)
        loss_alpha.sum().backward()
        self.alpha_opt.step()
        return loss_a.detach().cpu().numpy().astype(np.float64)
