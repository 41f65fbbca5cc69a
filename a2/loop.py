"""The one off-policy goal-conditioned training loop shared by every agent and task.

epochs x cycles x episodes; after EVERY training episode its segments are HER-stored,
the normalisers updated and ``grad_steps_per_episode`` gradient steps done. The last
``int(eta * J)`` episodes of each cycle are demonstrated (``a2.demo``). After every epoch:
K test episodes on the final goal without demonstrations (``test_success``) and, for
every subgoal i, K episodes guided by ``[0..i]`` (``demo_success_i``, success = subgoal i
achieved at the last step); the latter feed adaptive exploration (Eq. 4).

Randomness: one numpy generator (episode seeds, exploration, HER, batch sampling) and
SAC's own torch generator (reparameterisation noise); test episodes draw their reset seeds from a
generator of (seed, epoch) and never touch the training stream. All of it is in
``state_dict`` so that a resumed run continues bit for bit.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from a2.agents import make_agent
from a2.buffer import ReplayBuffer
from a2.config import LoopConfig
from a2.demo import EpisodeRecorder
from a2.explore import AdaptiveExploration


@dataclass
class EpisodeResult:
    success: bool
    steps: int
    final_index: int


class Trainer:
    def __init__(self, env, agent_name: str, agent_cfg, loop_cfg: LoopConfig, seed: int,
                 device: str = "cpu") -> None:
        self.env = env
        self.u = env.unwrapped
        self.agent_name = agent_name
        self.cfg = loop_cfg
        self.seed = int(seed)
        self.n_sub = int(self.u.n_subgoals)
        sp = self.u.observation_space if hasattr(self.u, "observation_space") else env.observation_space
        obs_dim = int(np.prod(sp["observation"].shape))
        goal_dim = int(np.prod(sp["desired_goal"].shape))
        torch.manual_seed(self.seed)
        self.rng = np.random.default_rng(self.seed)
        self.agent = make_agent(agent_name, obs_dim, goal_dim, env.action_space, agent_cfg, device, self.seed)
        act_space = env.action_space
        if self.agent.discrete:
            self.buffer = ReplayBuffer(loop_cfg.buffer_size, obs_dim, goal_dim, (), np.int64)
        else:
            if not (np.all(act_space.low == -1.0) and np.all(act_space.high == 1.0)):
                raise ValueError("continuous agents expect an action space of [-1, 1]")
            self.buffer = ReplayBuffer(loop_cfg.buffer_size, obs_dim, goal_dim, act_space.shape, np.float32)
        self.ae = AdaptiveExploration(agent_name, self.n_sub, loop_cfg.tau, agent_cfg)
        self.epoch = 0
        self.env_steps = 0
        self.grad_steps = 0
        self.wall_s = 0.0
        self.rows: list[dict[str, Any]] = []

    # ------------------------------------------------------------------ episodes
    def rollout(self, seed: int, guide_upto: int | None, explore: bool, train: bool) -> EpisodeResult:
        """One episode. ``guide_upto=i``: abstract demonstration [0..i]; None: final goal only."""
        u, last_sub = self.u, self.n_sub - 1
        guided = guide_upto is not None
        last = int(guide_upto) if guided else last_sub
        j = 0 if guided else last_sub
        obs, info = self.env.reset(seed=int(seed), options={"goal_index": j})
        rec = EpisodeRecorder(obs, info["subgoal_goals"]) if train else None
        steps = 0
        while True:
            params = self.ae.for_subgoal(j, self.env_steps) if explore else None
            action = self.agent.act(obs["observation"], obs["desired_goal"], params, self.rng)
            obs, reward, terminated, truncated, info = self.env.step(action)
            steps += 1
            if train:
                rec.step(action, obs, info["subgoal_goals"])
                self.env_steps += 1
            if guided and j < last and float(reward) == 0.0:
                if train:
                    rec.switch(j)
                j += 1
                obs = u.set_goal_index(j)
            if terminated or truncated:
                break
        success = j == last and bool(u.goal_achieved(obs["achieved_goal"], info["subgoal_goals"][last]))
        if train:
            for seg in rec.segments(last_label=j):
                self.buffer.store_segment(seg, u.compute_reward, self.cfg.her_k, self.rng)
            self.agent.update_normalizers(np.stack(rec.obs), np.stack(rec.ag))
        return EpisodeResult(success, steps, j)

    def train_episode(self, demo: bool) -> dict[str, float]:
        seed = int(self.rng.integers(2**31 - 1))
        self.rollout(seed, self.n_sub - 1 if demo else None, explore=True, train=True)
        sums: dict[str, float] = {}
        counts: dict[str, int] = {}
        for _ in range(self.cfg.grad_steps_per_episode):
            losses = self.agent.update(self.buffer.sample(self.agent.cfg.batch_size, self.rng))
            self.grad_steps += 1
            for k, v in losses.items():
                sums[k] = sums.get(k, 0.0) + v
                counts[k] = counts.get(k, 0) + 1
        self.agent.sync_acting()
        return {k: sums[k] / counts[k] for k in sums} | {f"_n_{k}": counts[k] for k in counts}

    def test(self) -> tuple[float, np.ndarray]:
        """(final-goal success without demos, per-subgoal demo-guided success)."""
        K = self.cfg.test_episodes
        seeds = np.random.default_rng([self.seed, 7919, self.epoch]).integers(
            2**31 - 1, size=(self.n_sub + 1, K))
        final = np.mean([self.rollout(s, None, False, False).success for s in seeds[0]]) if K else np.nan
        demo = np.array([np.mean([self.rollout(s, i, False, False).success for s in seeds[i + 1]])
                         if K else np.nan for i in range(self.n_sub)])
        return float(final), demo

    # ------------------------------------------------------------------ epochs
    def run_epoch(self) -> dict[str, Any]:
        t0 = time.perf_counter()
        c = self.cfg
        loss_sum: dict[str, float] = {}
        loss_n: dict[str, int] = {}
        for _cycle in range(c.cycles):
            for j in range(c.episodes_per_cycle):
                out = self.train_episode(c.is_demo_episode(j))
                for k, v in out.items():
                    if not k.startswith("_n_"):
                        n = out[f"_n_{k}"]
                        loss_sum[k] = loss_sum.get(k, 0.0) + v * n
                        loss_n[k] = loss_n.get(k, 0) + n
        self.epoch += 1
        final, demo = self.test()
        self.ae.update(demo)
        self.wall_s += time.perf_counter() - t0
        row: dict[str, Any] = {"epoch": self.epoch, "env_steps": self.env_steps,
                               "grad_steps": self.grad_steps, "wall_s": round(self.wall_s, 3),
                               "test_success": final}
        for i in range(self.n_sub):
            row[f"demo_success_{i}"] = float(demo[i])
        S = self.ae.reported_S()
        for i in range(self.n_sub):
            row[f"ae_rate_{i}"] = float(S[i])
        for name, vec in self.ae.params(self.env_steps).items():
            for i in range(self.n_sub):
                row[f"{name}_{i}"] = float(vec[i])
        keys = ["loss_critic"] + (["loss_actor"] if self.agent_name != "dqn" else [])
        for k in keys:
            row[k] = loss_sum[k] / loss_n[k] if loss_n.get(k) else float("nan")
        if self.agent_name == "sac":
            row["alpha"] = self.agent.alpha
        row["buffer_size"] = len(self.buffer)
        self.rows.append(row)
        return row

    def done(self) -> bool:
        return self.epoch >= self.cfg.epochs

    # ------------------------------------------------------------------ state
    def state_dict(self) -> dict[str, Any]:
        env_rng = getattr(self.u, "_np_random", None)
        return {
            "epoch": self.epoch, "env_steps": self.env_steps, "grad_steps": self.grad_steps,
            "wall_s": self.wall_s, "rows": [dict(r) for r in self.rows],
            "agent": self.agent.state_dict(), "buffer": self.buffer.state_dict(),
            "ae": self.ae.state_dict(), "rng": self.rng.bit_generator.state,
            "torch_rng": torch.get_rng_state(),
            "env_rng": None if env_rng is None else env_rng.bit_generator.state,
        }

    def load_state_dict(self, s: dict[str, Any]) -> None:
        self.epoch, self.env_steps = int(s["epoch"]), int(s["env_steps"])
        self.grad_steps, self.wall_s = int(s["grad_steps"]), float(s["wall_s"])
        self.rows = [dict(r) for r in s["rows"]]
        self.agent.load_state_dict(s["agent"])
        self.buffer.load_state_dict(s["buffer"])
        self.ae.load_state_dict(s["ae"])
        self.rng.bit_generator.state = s["rng"]
        torch.set_rng_state(s["torch_rng"].cpu())
        if s.get("env_rng") is not None:
            bitgen = getattr(np.random, s["env_rng"]["bit_generator"])()
            bitgen.state = s["env_rng"]
            self.u._np_random = np.random.Generator(bitgen)
