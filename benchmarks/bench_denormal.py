"""Cost of subnormal Adam moments, and what flushing them to zero buys.

A ReLU unit that has died gets exactly zero gradient, so its Adam moments shrink by
beta1 / beta2 every step and spend thousands of steps in the subnormal range (below
1.2e-38 in float32), where x86 arithmetic takes a slow path. In GridDoorKey25 DQN runs
about 45 % of the moments were subnormal after 10 paper epochs. This script rebuilds that
state on the stacked DQN network (paper sizes, R runs): a share ``--dead`` of every
parameter's entries gets subnormal moments and zero gradient, the rest normal ones, and
times ``--steps`` optimiser steps with denormal flushing off and on (state re-made before
each repetition; process CPU time, one torch thread). ``a2.loop.Trainer`` switches flushing
on; the ratio printed is what that saves on the optimiser alone.

    .venv/bin/python benchmarks/bench_denormal.py [--runs 5] [--dead 0.45] [--steps 300] [--reps 3]
"""

from __future__ import annotations

import argparse
import time

import torch
from gymnasium import spaces

from a2.agents import make_agent
from a2.config import agent_config

torch.set_num_threads(1)


def build(runs: int):
    """A paper-sized GridDoorKey DQN agent of ``runs`` stacked runs (obs 9, goal 2, 3 actions)."""
    return make_agent("dqn", 9, 2, spaces.Discrete(3), agent_config("dqn"), [11 * (i + 1) for i in range(runs)])


def set_state(opt: torch.optim.Optimizer, params: list, dead: float, gen: torch.Generator) -> None:
    """Moments and gradients as after many steps with a share ``dead`` of dead entries."""
    for p in params:
        mask = torch.rand(p.shape, generator=gen) < dead
        g = torch.randn(p.shape, generator=gen) * 1e-3
        p.grad = torch.where(mask, torch.zeros_like(g), g)
        st = opt.state[p]
        st["step"] = torch.tensor(10_000.0)
        st["exp_avg"] = torch.where(mask, torch.full_like(g, 3e-39), g * 0.1)
        st["exp_avg_sq"] = torch.where(mask, torch.full_like(g, 8e-39), g * g)


def time_steps(agent, dead: float, steps: int, reps: int, flush: bool) -> float:
    """CPU seconds per optimiser step, best of ``reps``."""
    opt, params = agent.opt, list(agent.q.parameters())
    gen = torch.Generator().manual_seed(0)
    best = float("inf")
    for _ in range(reps):
        torch.set_flush_denormal(False)
        set_state(opt, params, dead, gen)
        torch.set_flush_denormal(flush)
        t0 = time.process_time()
        for _ in range(steps):
            opt.step()
        best = min(best, (time.process_time() - t0) / steps)
    torch.set_flush_denormal(False)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="stacked runs (a batch of R)")
    ap.add_argument("--dead", type=float, default=0.45, help="share of entries with dead units")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--reps", type=int, default=3)
    a = ap.parse_args()
    agent = build(a.runs)
    if not torch.set_flush_denormal(True):
        print("this CPU cannot flush subnormal floats; nothing to measure")
        return
    slow = time_steps(agent, a.dead, a.steps, a.reps, flush=False)
    fast = time_steps(agent, a.dead, a.steps, a.reps, flush=True)
    print(f"DQN Adam step, R={a.runs}, {a.dead:.0%} dead entries: {slow * 1e6:.0f} us without flushing, "
          f"{fast * 1e6:.0f} us with it: {slow / fast:.2f}x")


if __name__ == "__main__":
    main()
