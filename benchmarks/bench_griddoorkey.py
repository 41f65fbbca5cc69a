"""Benchmark GridDoorKey against plain minigrid DoorKey, and measure its solver and random play.

For each size it prints, from one run on one machine:
- step rate (steps per second, uniform random actions among left/right/forward,
  resetting when an episode ends) of our env and of minigrid's ``DoorKeyEnv(size=N)``
  built directly (no wrappers), and their ratio;
- the mean cost of a reset of both;
- the scripted solver's success share within the task's T and a seeded random
  policy's final-goal success share, over ``--episodes`` seeded episodes.

Usage: ``.venv/bin/python benchmarks/bench_griddoorkey.py [--steps 20000] [--episodes 200] [--json FILE]``
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
from minigrid.envs.doorkey import DoorKeyEnv  # noqa: E402

from a2.envs import make, make_solver  # noqa: E402
from a2.envs.rollout import RandomPolicy, success_share  # noqa: E402


def step_rate(env, actions: np.ndarray, repeats: int = 3) -> float:
    """Best of ``repeats`` timings of stepping through ``actions`` (steps per second)."""
    best = 0.0
    for r in range(repeats):
        env.reset(seed=r)
        step = env.step
        t0 = time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = step(a)
            if terminated or truncated:
                env.reset()
        best = max(best, len(actions) / (time.perf_counter() - t0))
    return best


def reset_cost_us(env, n: int, repeats: int = 3) -> float:
    """Best of ``repeats`` mean reset times, in microseconds."""
    best = float("inf")
    env.reset(seed=0)
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            env.reset()
        best = min(best, (time.perf_counter() - t0) / n * 1e6)
    return best


def bench(size: int, steps: int, episodes: int, resets: int) -> dict:
    task = f"griddoorkey{size}"  # a label; any size >= 5 is built from the 15 entry
    actions = [int(a) for a in np.random.default_rng(size).integers(0, 3, steps)]
    ours = make("griddoorkey15", size=size)
    theirs = DoorKeyEnv(size=size)  # minigrid's own T = 10 N^2: it rarely resets
    # Same horizon for ours so that both mostly measure steps, not resets.
    ours_long = make("griddoorkey15", size=size, max_episode_steps=theirs.max_steps)
    ours_rate = step_rate(ours_long, actions)
    theirs_rate = step_rate(theirs, actions)
    row = {
        "task": task,
        "ours_steps_per_s": ours_rate,
        "ours_steps_per_s_reset_at_T": step_rate(ours, actions),
        "minigrid_steps_per_s": theirs_rate,
        "step_ratio": ours_rate / theirs_rate,
        "ours_reset_us": reset_cost_us(ours, resets),
        "minigrid_reset_us": reset_cost_us(theirs, resets),
        "max_episode_steps": int(ours.unwrapped.max_episode_steps),
        "episodes": episodes,
        "solver_success": success_share(ours, make_solver("griddoorkey15", ours), episodes, seed=0),
        "random_success": success_share(ours, RandomPolicy(ours, seed=0), episodes, seed=0),
    }
    return row


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[15, 25, 35])
    p.add_argument("--steps", type=int, default=20000, help="random steps per timing (default 20000)")
    p.add_argument("--episodes", type=int, default=200, help="episodes per success share (default 200)")
    p.add_argument("--resets", type=int, default=500, help="resets per timing (default 500)")
    p.add_argument("--json", type=Path, default=None, help="also write the rows as JSON here")
    args = p.parse_args(argv)
    for size in args.sizes:
        if size < 5:
            p.error(f"--sizes must be >= 5 (got {size})")
    rows = [bench(n, args.steps, args.episodes, args.resets) for n in args.sizes]
    head = f"{'task':<14} {'ours st/s':>10} {'minigrid st/s':>13} {'ratio':>6} {'ours reset':>11} {'mg reset':>9} {'T':>3} {'solver':>7} {'random':>7}"
    print(head)
    for r in rows:
        print(
            f"{r['task']:<14} {r['ours_steps_per_s']:>10.0f} {r['minigrid_steps_per_s']:>13.0f} "
            f"{r['step_ratio']:>5.1f}x {r['ours_reset_us']:>9.1f}us {r['minigrid_reset_us']:>7.1f}us "
            f"{r['max_episode_steps']:>3d} {r['solver_success']:>7.3f} {r['random_success']:>7.3f}"
        )
    print(f"(success shares over {args.episodes} seeded episodes within T; step rates: best of 3 x {args.steps} random steps,")
    print(" both envs with minigrid's horizon 10 N^2; ours resetting at its own T instead:", end="")
    print("".join(f" {r['task']} {r['ours_steps_per_s_reset_at_T']:.0f} st/s;" for r in rows).rstrip(";") + ")")
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
