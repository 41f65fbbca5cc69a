"""Part 1 of the GPU check, device against CPU, and the pieces the timed parts share: the device,
agents at the paper's sizes with fixed normaliser data, replay batches, weight snapshots, the
float64 twin, CPU-drawn SAC noise, and the gap measures the verdict uses (bench_gpu.py's docstring,
"Tolerance", says why the verdict is built so)."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np
import torch
from gymnasium import spaces

from a2.agents import Agent, make_agent
from a2.config import agent_config

GRID_DIMS = (9, 2, 3)
"""GridDoorKey: observation and goal sizes and number of actions."""
ROBOT_DIMS = (26, 7, 3)
"""ChestPush: observation, goal and action sizes, written out so that the GPU machine needs no
pybullet (a test checks them against the env); BlockStack's 41 / 10 / 4 change only the first layer."""
FLOOR = 1e-6
"""Smallest tolerance of the device check (when float32 and float64 happen to agree closely)."""


# ----------------------------------------------------------------------------- building blocks

def resolve_device(name: str) -> torch.device:
    """The torch device, or exit 2 with one line naming what is missing and what to do."""
    if name == "cuda" and not torch.cuda.is_available():
        print(f"bench_gpu: --device cuda asked for, but torch {torch.__version__} sees no CUDA GPU "
              f"(its CUDA build: {torch.version.cuda or 'none'}); run it where an NVIDIA GPU and a CUDA "
              "build of torch are installed, or pass --device cpu", file=sys.stderr)
        raise SystemExit(2)
    return torch.device(name)


def sync(device: torch.device) -> None:
    """Wait for queued kernels, so that a timer reads finished work."""
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def build_agent(name: str, runs: int, device: torch.device | str) -> Agent:
    """An agent of ``runs`` stacked runs (seeds 11, 22, ...) at the paper's sizes, its normalisers
    fed the same fixed data wherever it is built, so that every copy normalises alike."""
    obs, goal, act = GRID_DIMS if name == "dqn" else ROBOT_DIMS
    space = spaces.Discrete(act) if name == "dqn" else spaces.Box(-1.0, 1.0, (act,), np.float32)
    seeds = [11 * (i + 1) for i in range(runs)]
    agent = make_agent(name, obs, goal, space, agent_config(name), seeds, str(device))
    rng = np.random.default_rng(7)
    for r in range(runs):
        agent.update_normalizers(r, rng.normal(0.3, 2.0, (200, obs)), rng.normal(-0.2, 1.5, (200, goal)))
    return agent


def replay_batch(agent: Agent, seed: int) -> dict[str, np.ndarray]:
    """A replay batch ``(R, B, ...)`` shaped as ``Trainer.sample`` returns it; 80 % of rewards -1."""
    rng = np.random.default_rng(seed)
    shape = (agent.n_runs, agent.cfg.batch_size)
    if agent.discrete:
        action = rng.integers(0, agent.n_actions, shape)
    else:
        action = rng.uniform(-1.0, 1.0, (*shape, agent.act_dim)).astype(np.float32)
    reward = -(rng.random(shape) < 0.8).astype(np.float32)
    return {"obs": rng.normal(size=(*shape, agent.obs_dim)).astype(np.float32),
            "next_obs": rng.normal(size=(*shape, agent.obs_dim)).astype(np.float32),
            "goal": rng.normal(size=(*shape, agent.goal_dim)).astype(np.float32),
            "action": action, "reward": reward, "mask": (reward != 0.0).astype(np.float32)}


def weights(agent: Agent) -> dict[str, torch.Tensor]:
    """Every network tensor (online and target) and SAC's temperature, ``(R, ...)``, as CPU float64."""
    out = {f"{k}.{n}": v.detach().to("cpu", torch.float64)
           for k, m in agent.modules().items() for n, v in m.state_dict().items()}
    if hasattr(agent, "log_alpha"):
        out["log_alpha"] = agent.log_alpha.detach().to("cpu", torch.float64)
    return out


def to_float64(agent: Agent) -> None:
    """Turn a CPU agent into its float64 twin in place (same values; the optimisers keep their
    tensors): the reference that shows how far float32 rounding alone moves the results."""
    for m in agent.modules().values():
        m.double()
    if hasattr(agent, "log_alpha"):
        agent.log_alpha.data = agent.log_alpha.data.double()
    as_tensor = agent._t

    def as_float64(a: np.ndarray) -> torch.Tensor:
        t = as_tensor(a)
        return t.double() if t.is_floating_point() else t

    agent._t = as_float64


@contextlib.contextmanager
def cpu_drawn_noise(agent: Agent) -> Iterator[None]:
    """While active, SAC's noise comes from CPU generators seeded as a CPU agent's, drawn in
    float32 and then moved to the agent's device and dtype: the CPU agent's numbers (a CUDA
    generator would draw others; see bench_gpu.py's docstring). No-op for DQN and DDPG."""
    if not hasattr(agent, "gens"):
        yield
        return
    own, randn = agent.gens, torch.randn
    agent.gens = [torch.Generator().manual_seed(s) for s in agent.seeds]

    def drawn_on_cpu(*size, generator=None, device=None, dtype=None, **kw):
        return randn(*size, generator=generator, dtype=torch.float32, **kw).to(device=device, dtype=dtype)

    torch.randn = drawn_on_cpu
    try:
        yield
    finally:
        torch.randn, agent.gens = randn, own


def take_steps(agent: Agent, batches: Sequence[dict], same_noise: bool) -> list[dict[str, np.ndarray]]:
    """One ``agent.update`` per batch; the losses of every step."""
    with cpu_drawn_noise(agent) if same_noise else contextlib.nullcontext():
        return [agent.update(b) for b in batches]


# ----------------------------------------------------------------------------- 1. agreement

def max_gap(a: dict[str, torch.Tensor], b: dict[str, torch.Tensor]) -> float:
    """Largest absolute difference over all entries of two equally keyed tensor dicts."""
    return max(float((a[k] - b[k]).abs().max()) for k in a)


def update_gap(a: dict[str, torch.Tensor], b: dict[str, torch.Tensor], start: dict[str, torch.Tensor]) -> float:
    """Per run r: |a_r - b_r| / |a_r - start_r| over all its tensors (how much of run r's weight change
    over the steps the two disagree on); the largest over the runs."""
    runs = next(iter(a.values())).shape[0]
    gaps = []
    for r in range(runs):
        diff = sum(float(((a[k][r] - b[k][r]) ** 2).sum()) for k in a)
        moved = sum(float(((a[k][r] - start[k][r]) ** 2).sum()) for k in a)
        gaps.append((diff / moved) ** 0.5 if moved > 0 else float("inf"))
    return max(gaps)


def loss_gap(a: list[dict], b: list[dict], relative: bool) -> float:
    """Largest difference of any loss of any run at any step, absolute or over the mean |loss| of its kind."""
    out = 0.0
    for k in a[0]:
        x, y = np.stack([s[k] for s in a]), np.stack([s[k] for s in b])
        scale = float(np.mean(np.abs(x))) if relative else 1.0
        out = max(out, float(np.max(np.abs(x - y))) / max(scale, 1e-12))
    return out


def agreement(name: str, device: torch.device, runs: int, steps: int, factor: float) -> dict[str, Any]:
    """Device against CPU after ``steps`` updates from one start; float64 gives the rounding scale."""
    cpu, dev, f64 = (build_agent(name, runs, d) for d in ("cpu", device, "cpu"))
    to_float64(f64)
    start = weights(cpu)
    start_gap = max_gap(start, weights(dev))
    batches = [replay_batch(cpu, 100 + i) for i in range(steps)]
    on_gpu = device.type != "cpu"
    l_cpu, l_dev = take_steps(cpu, batches, False), take_steps(dev, batches, on_gpu)
    l_64 = take_steps(f64, batches, True)
    w_cpu, w_dev, w_64 = weights(cpu), weights(dev), weights(f64)
    out = {"agent": name, "runs": runs, "steps": steps, "start_gap": start_gap,
           "max_weight_gap": max_gap(w_cpu, w_dev), "max_loss_gap": loss_gap(l_cpu, l_dev, False),
           "update_gap": update_gap(w_cpu, w_dev, start), "loss_gap": loss_gap(l_cpu, l_dev, True),
           "f64_update_gap": update_gap(w_cpu, w_64, start), "f64_loss_gap": loss_gap(l_cpu, l_64, True)}
    if on_gpu:
        out["update_tol"] = max(FLOOR, factor * out["f64_update_gap"])
        out["loss_tol"] = max(FLOOR, factor * out["f64_loss_gap"])
        out["ok"] = start_gap == 0 and out["update_gap"] <= out["update_tol"] and out["loss_gap"] <= out["loss_tol"]
    else:  # the same kernels on the same data: bit equality
        out["update_tol"] = out["loss_tol"] = 0.0
        out["ok"] = start_gap == 0 and out["max_weight_gap"] == 0 and out["max_loss_gap"] == 0
    return out
