"""What the pinned numerics cost: training throughput pinned over native, solo and batched.

For each agent (DQN on griddoorkey15, DDPG and SAC on chestpush) and batch size R, the same
measurement as ``bench_batched.py`` (paper settings, ADAE, env steps with training per CPU
second of the fastest timed cycle) is taken twice, each in a fresh process: once with
``A2_NUMERICS=pinned`` (``a2.numerics.PINNED``, the default of every ``a2`` command) and once
with ``A2_NUMERICS=native`` (each library picks its fastest path for this CPU). The printed
ratio is native throughput over pinned: how many times longer a pinned run takes.

    .venv/bin/python benchmarks/bench_numerics.py [--sizes 1,5] [--agents dqn,ddpg] [--cycles 2]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def child(agent: str, task: str, R: int, cycles: int, warmup: int) -> None:
    """In a fresh process: pin (or not, by A2_NUMERICS) before torch loads, then measure."""
    from a2 import numerics

    numerics.pin()
    sys.path.insert(0, str(HERE))
    import torch

    torch.set_num_threads(1)
    from a2.loop import flush_denormals

    flush_denormals()
    from bench_batched import throughput

    steps, _ = throughput(agent, task, R, cycles, warmup)
    print(json.dumps({"steps_per_s": steps, "in_effect": numerics.observed()}))


def measure(mode: str, agent: str, task: str, R: int, cycles: int, warmup: int) -> dict:
    env = dict(os.environ, A2_NUMERICS=mode, OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    out = subprocess.run([sys.executable, __file__, "--child", agent, task, str(R), str(cycles), str(warmup)],
                         env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "--child":
        a, t, R, c, w = sys.argv[2:7]
        child(a, t, int(R), int(c), int(w))
        return
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", default="1,5")
    p.add_argument("--agents", default="dqn,ddpg,sac")
    p.add_argument("--cycles", type=int, default=2, help="timed cycles; the fastest counts (default 2)")
    p.add_argument("--warmup", type=int, default=1)
    a = p.parse_args()
    cases = {"dqn": "griddoorkey15", "ddpg": "chestpush", "sac": "chestpush"}
    print(f"{'agent':5} {'task':14} {'R':>3} {'native st/s':>12} {'pinned st/s':>12} {'cost':>6}")
    for agent in a.agents.split(","):
        for R in (int(x) for x in a.sizes.split(",")):
            nat = measure("native", agent, cases[agent], R, a.cycles, a.warmup)
            pin = measure("pinned", agent, cases[agent], R, a.cycles, a.warmup)
            ratio = nat["steps_per_s"] / pin["steps_per_s"]
            print(f"{agent:5} {cases[agent]:14} {R:>3} {nat['steps_per_s']:>12.0f} {pin['steps_per_s']:>12.0f} "
                  f"{ratio:>5.2f}x", flush=True)


if __name__ == "__main__":
    main()
