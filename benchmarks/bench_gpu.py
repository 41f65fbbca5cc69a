"""GPU check: do the batched updates agree with the CPU, how fast are they, what would the paper cost?

One script to take to a machine with a CUDA GPU, sized to finish there in a few minutes (it was
written on a machine without one and has not run on a GPU yet; benchmarks/README.md says how to run
it there). In one process and in this order it measures:

1. **Agreement.** For DQN, DDPG and SAC (built through ``a2.agents.make_agent`` as
   ``a2.loop.Trainer`` builds them), a batch of ``--check-runs`` stacked runs on the device and
   the same runs on the CPU take ``--check-steps`` gradient steps on the same replay batches from
   identical initial weights (the same seeds: every network is drawn from per-run CPU generators
   before it is moved) and identical normaliser statistics. Reported: the largest absolute
   difference of any weight (online and target networks, SAC's temperature) and of any loss, and
   the two numbers the verdict uses (see "Tolerance").
2. **Update throughput** of the stacked update at every R of ``--sizes`` (paper batches: 1, 5, 15,
   55), on the device and on the CPU (one torch thread, as ``a2 train`` uses by default): updates
   per second and run-updates per second (R x updates/s).
3. **Sharing the device:** ``--contention-procs`` processes (16: one per core of the GPU machine)
   run the R = ``--contention-runs`` update of each agent at the same moment; the factor by which
   one update slows down is what the projection charges for sharing one GPU.
4. **One paper epoch** of a 5-run GridDoorKey15 DQN batch (ADAE, seeds 11-55) on the device,
   through ``a2.loop.Trainer`` with the paper's ``LoopConfig``, timed per cycle and for its tests.
5. **A projection** of the wall hours of every paper run (config/figures.yaml x the seeds in
   config/config.yaml, batched as the workflow batches them) on one 16-core machine whose 16
   processes each train a batch with the updates on the GPU. Its assumptions are printed with it.
   ``--project-from FILE`` recomputes it from an earlier run's ``--json`` file (on a machine that
   has PyYAML and jsonschema, which reading the figure declaration needs).

The CPU work of a run besides its updates (env steps, acting, HER storage, replay sampling,
tests) cannot be measured on a GPU machine without pybullet, and it cannot be read off the cost
table by subtracting the updates either: the table's epochs and an update timed on another machine
or day do not share a clock (ChestPush DDPG: 609 s per epoch in the table less 32,000 updates at the
17 ms timed here on the shared box leaves 65 s, against 94 s measured directly; GridDoorKey15
comes out negative). So it is measured once on a machine with every env: ``--cpu-work`` writes
benchmarks/cpu_work.csv (a cycle with the updates switched off x 50, timed test episodes, and one
replay sample per gradient step).

Tolerance. On ``--device cpu`` the "device" agent is a second CPU agent and the check demands bit
equality: the same kernels on the same data give the same bits (this is what makes a batch of runs
equal to its solo runs). On a GPU the arithmetic is float32 in another order (cuBLAS splits the
128-row and 256-wide sums differently, CUDA's exp/log/tanh round differently), so results differ in
their last bits, and Adam, whose steps are about lr = 1e-3 whatever the gradient's size, turns
last-bit changes of near-zero gradients into visible weight changes (DDPG's saturated tanh actor:
1 - tanh^2 cancels to a few ulp). A fixed bound on the largest weight difference therefore either
passes real faults or fails correct float32. The check instead compares with the sensitivity of the
same computation, measured in the same run: the CPU float32 result against the same steps in
float64 (same weights, batches and noise). Both device and CPU float32 are that far from the exact
result, so they are at most about twice that far apart; the pass mark is ``--factor`` (10) times it
(at least 1e-6), applied to two numbers: per run, the norm of the difference of the weights divided
by the norm of the CPU run's own weight change over the steps (largest over runs), and the largest
loss difference divided by the mean absolute loss. Measured on the 2-core development machine at
R = 5, 4 steps: float32 against float64 gave 3.8e-6 (DQN), 1.7e-3 (DDPG) and 8.0e-5 (SAC) for the
weights and at most 3.1e-6 for the losses; inputs perturbed by 2^-11 (TF32's rounding) gave 3.2e-2,
5.7e-2 and 9.1e-2 for the weights and 2.2e-4 to 1.2e-3 for the losses, so TF32 products would fail
(a test checks this); a wrong row, run slice, noise draw or target network changes the update by
order 1 and fails by far.

SAC draws its reparameterisation noise from a generator on its device, and a CUDA generator gives
other numbers than a CPU one with the same seed: a SAC run on a GPU is another (equally valid)
sample of the same run. For the check the device agent draws its noise from CPU generators seeded
as the CPU agent's (then moves it), so that only the arithmetic is compared.

    .venv/bin/python benchmarks/bench_gpu.py [--json gpu.json]          # on the GPU machine
    .venv/bin/python benchmarks/bench_gpu.py --device cpu --sizes 1,2 --steps 2 --warmup 1 \\
        --check-runs 2 --check-steps 2 --contention-procs 2 --contention-runs 1 \\
        --contention-steps 2 --epoch-cycles 1 --epoch-grad-steps 2 --epoch-runs 2   # tiny, CPU
    .venv/bin/python benchmarks/bench_gpu.py --cpu-work [--pairs griddoorkey15:dqn,...]
    .venv/bin/python benchmarks/bench_gpu.py --project-from gpu.json
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import heapq
import json
import multiprocessing as mp
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium import spaces

from a2.agents import Agent, make_agent
from a2.config import AGENTS, agent_config, loop_config

ROOT = Path(__file__).resolve().parents[1]
CPU_WORK = ROOT / "benchmarks" / "cpu_work.csv"
PAIRS = (("griddoorkey15", "dqn"), ("griddoorkey25", "dqn"), ("griddoorkey35", "dqn"),
         ("chestpush", "ddpg"), ("chestpush", "sac"), ("chestpickandplace", "ddpg"),
         ("chestpickandplace", "sac"), ("blockstack", "ddpg"), ("blockstack", "sac"))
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
    generator would draw others; see the module docstring). No-op for DQN and DDPG."""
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


# ----------------------------------------------------------------------------- 2. throughput

def update_rate(name: str, runs: int, device: torch.device, steps: int, warmup: int, max_s: float) -> dict[str, Any]:
    """Seconds per stacked update of ``runs`` runs, numpy batch in and losses out as in training:
    ``warmup`` untimed updates, then up to ``steps`` timed ones, stopping (after an even number,
    for SAC's delayed actor) once ``max_s`` seconds have passed."""
    agent = build_agent(name, runs, device)
    batch = replay_batch(agent, 1)
    for _ in range(warmup):
        agent.update(batch)
    sync(device)
    if device.type == "cuda":
        torch.cuda.reset_peak_memory_stats(device)
    n, t0 = 0, time.perf_counter()
    while n < steps and not (n >= 2 and n % 2 == 0 and time.perf_counter() - t0 > max_s):
        agent.update(batch)
        n += 1
    sync(device)
    dt = (time.perf_counter() - t0) / n
    peak = torch.cuda.max_memory_allocated(device) / 2**20 if device.type == "cuda" else float("nan")
    return {"agent": name, "device": device.type, "runs": runs, "updates": n, "s_per_update": dt,
            "updates_per_s": 1.0 / dt, "run_updates_per_s": runs / dt, "peak_device_mb": peak}


def throughput(agents: Sequence[str], sizes: Sequence[int], devices: Sequence[torch.device], steps: int,
               warmup: int, max_s: float) -> list[dict[str, Any]]:
    """``update_rate`` of every agent x device x R, freeing device memory in between."""
    rows = []
    for name in agents:
        for device in devices:
            for R in sizes:
                rows.append(update_rate(name, R, device, steps, warmup, max_s))
                if device.type == "cuda":
                    torch.cuda.empty_cache()
    return rows


# ----------------------------------------------------------------------------- 3. sharing the device

def _contention_worker(cfg: dict[str, Any], barrier, queue) -> None:
    """One of the concurrent processes: per agent, warm up, wait for all the others, time the updates."""
    torch.set_num_threads(1)
    device, out = torch.device(cfg["device"]), {}
    try:
        for name in cfg["agents"]:
            agent = build_agent(name, cfg["runs"], device)
            batch = replay_batch(agent, 1)
            for _ in range(cfg["warmup"]):
                agent.update(batch)
            sync(device)
            barrier.wait()
            t0 = time.perf_counter()
            for _ in range(cfg["steps"]):
                agent.update(batch)
            sync(device)
            out[name] = (time.perf_counter() - t0) / cfg["steps"]
            del agent
        queue.put(out)
    except Exception as e:  # noqa: BLE001 -- handed to the parent, which must not wait forever
        barrier.abort()
        queue.put({"error": f"{type(e).__name__}: {e}"})


def contention(agents: Sequence[str], procs: int, runs: int, device: torch.device, steps: int,
               warmup: int, timeout: float = 90.0) -> dict[str, Any]:
    """Mean seconds per update of ``procs`` processes updating at once. CUDA needs spawned
    processes (each its own context; a forked CUDA context is unusable), the CPU forks (fast)."""
    ctx = mp.get_context("spawn" if device.type == "cuda" else "fork")
    barrier, queue = ctx.Barrier(procs, timeout=timeout), ctx.Queue()
    cfg = {"agents": list(agents), "runs": runs, "device": device.type, "steps": steps, "warmup": warmup}
    workers = [ctx.Process(target=_contention_worker, args=(cfg, barrier, queue), daemon=True) for _ in range(procs)]
    for w in workers:
        w.start()
    try:
        results = [queue.get(timeout=timeout * (len(agents) + 1)) for _ in workers]
    except Exception as e:  # noqa: BLE001 -- queue.Empty: a worker died without a word
        results = [{"error": f"no answer from every worker ({type(e).__name__})"}]
    for w in workers:
        w.join(timeout=30)
    errors = [r["error"] for r in results if "error" in r]
    if errors:
        return {"procs": procs, "runs": runs, "error": errors[0]}
    per = {name: float(np.mean([r[name] for r in results])) for name in agents}
    return {"procs": procs, "runs": runs, "steps": steps, "s_per_update": per}


# ----------------------------------------------------------------------------- 4. one paper epoch

def paper_epoch(device: torch.device, runs: int, cycles: int, grad_steps: int) -> dict[str, Any]:
    """One epoch of a GridDoorKey15 DQN batch (ADAE, seeds 11, 22, ...) with the paper's loop
    settings and tests. With fewer than 50 cycles the 50-cycle epoch is extrapolated from the
    cycles after the first (the first also pays for warm-up and a near-empty buffer)."""
    from a2.envs import make
    from a2.loop import RunSpec, Trainer

    paper = loop_config("griddoorkey15", "paper", 0.75, 0.3)
    cfg = replace(paper, cycles=cycles, grad_steps_per_episode=grad_steps)
    specs = [RunSpec(11 * (i + 1), 0.75, 0.3) for i in range(runs)]
    tr = Trainer([make("griddoorkey15") for _ in specs], "dqn", agent_config("dqn"), cfg, specs, str(device))
    marks: list[float] = []
    t0 = time.perf_counter()
    rows = tr.run_epoch(on_cycle=lambda c: marks.append(time.perf_counter()))
    test_s = time.perf_counter() - marks[-1]
    per_cycle = np.diff([t0, *marks])
    typical = float(np.median(per_cycle[1:])) if cycles > 1 else float(per_cycle[0])
    train_s = float(per_cycle[0]) + typical * (paper.cycles - 1)
    if cycles == paper.cycles:
        train_s = float(marks[-1] - t0)
    for r in tr.runs:
        r.env.close()
    return {"device": device.type, "runs": runs, "cycles_run": cycles, "first_cycle_s": float(per_cycle[0]),
            "typical_cycle_s": typical, "test_s": test_s, "epoch_s": train_s + test_s,
            "extrapolated": cycles != paper.cycles, "paper_sized": grad_steps == paper.grad_steps_per_episode,
            "grad_steps_per_episode": grad_steps,
            "updates_per_epoch": paper.cycles * paper.episodes_per_cycle * grad_steps,
            "test_success": [float(x["test_success"]) for x in rows]}


# ----------------------------------------------------------------------------- CPU work (--cpu-work)

def cpu_work(task: str, agent: str) -> dict[str, Any]:
    """CPU seconds (process time, one thread) per run-epoch of a solo paper run spent on anything but
    its gradient steps: a cycle with the updates switched off (the faster of two, after a warm-up
    cycle: other jobs only ever add time) x 50, the tests from timed test episodes (as bench_cost.py
    does), and one replay sample per gradient step."""
    from a2.envs import make
    from a2.loop import Trainer

    paper = loop_config(task, "paper", 0.75, 0.3)
    tr = Trainer.solo(make(task), agent, agent_config(agent), replace(paper, grad_steps_per_episode=0), seed=11)
    cycles = []
    for _ in range(3):  # a warm-up cycle, then two timed ones
        t = time.process_time()
        for j in range(paper.episodes_per_cycle):
            tr.train_episode(j)
        cycles.append(time.process_time() - t)
    cycle_s = min(cycles[1:])
    t = time.process_time()
    for _ in range(100):
        tr.sample()
    sample_s = (time.process_time() - t) / 100
    t = time.process_time()
    for s in range(2):
        tr.rollout([0], [s], [None], False, False)
        tr.rollout([0], [s], [tr.n_sub - 1], False, False)
    test_s = (time.process_time() - t) / 4
    tr.runs[0].env.close()
    updates = paper.cycles * paper.episodes_per_cycle * paper.grad_steps_per_episode
    other = paper.cycles * cycle_s + (1 + tr.n_sub) * paper.test_episodes * test_s + updates * sample_s
    return {"task": task, "agent": agent, "other_s_per_run_epoch": round(other, 2), "cycle_s": round(cycle_s, 4),
            "test_episode_s": round(test_s, 5), "sample_s": round(sample_s, 7)}


def write_cpu_work(pairs: Sequence[tuple[str, str]], out: Path) -> None:
    """Measure ``cpu_work`` of every pair and write the CSV the projection reads."""
    torch.set_num_threads(1)
    rows = []
    for task, agent in pairs:
        rows.append(cpu_work(task, agent))
        print(rows[-1], flush=True)
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {out} ({len(rows)} rows)")


def read_cpu_work(path: Path) -> dict[tuple[str, str], float]:
    """(task, agent) -> CPU seconds per run-epoch besides updates; {} without the file."""
    if not path.exists():
        return {}
    with path.open(newline="") as fh:
        return {(r["task"], r["agent"]): float(r["other_s_per_run_epoch"]) for r in csv.DictReader(fh)}


# ----------------------------------------------------------------------------- 5. projection

@dataclass(frozen=True)
class Batch:
    """One training job of the paper's grid: R runs of one task and agent in one process."""

    task: str
    agent: str
    runs: int
    epochs: int
    updates: int
    """Gradient steps per epoch (cycles x episodes x steps per episode)."""
    other_s: float
    """CPU seconds per run-epoch besides the updates (benchmarks/cpu_work.csv)."""
    startup_s: float
    """Start-up of the process: the cost table's seconds_per_run - epochs x seconds_per_epoch."""
    table_run_s: float
    """The cost table's seconds per solo run on the CPU (what the workflow budgets)."""


def paper_batches(grouping: str, max_runs: int, work: dict[tuple[str, str], float],
                  work_path: Path) -> tuple[list[Batch], int]:
    """The paper's runs, grouped into batches the workflow's way, and their number. Needs PyYAML
    and jsonschema (a2.experiments.spec reads and checks figures.yaml)."""
    import yaml

    from a2.experiments.batches import train_groups
    from a2.experiments.estimates import cost_row, read_cost_table
    from a2.experiments.spec import load

    spec = load(ROOT / "config" / "figures.yaml")
    runs = spec.runs(yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["seeds"])
    table = read_cost_table(ROOT / "config" / "cost_table.csv")
    out = []
    for g in train_groups(spec, runs, grouping, max_runs):
        row = cost_row(table, g.task, g.agent, "paper")
        if row is None or (g.task, g.agent) not in work:
            raise ValueError(f"{g.task}/{g.agent}: no paper row in config/cost_table.csv or no row in "
                             f"{work_path} (bench_cost.py --scales paper; bench_gpu.py --cpu-work)")
        lc = loop_config(g.task, "paper")
        startup = max(0.0, row["seconds_per_run"] - row["epochs"] * row["seconds_per_epoch"])
        out.append(Batch(g.task, g.agent, len(g.runs), lc.epochs, lc.cycles * lc.episodes_per_cycle
                         * lc.grad_steps_per_episode, work[(g.task, g.agent)], startup, row["seconds_per_run"]))
    return out, len(runs)


def time_at(points: dict[int, float], R: int) -> float:
    """Seconds per update at R from the measured sizes: linear between them; below them the
    smallest size's (fewer runs are never assumed cheaper than measured); above them the last two
    sizes' line (one size measured: proportional to R)."""
    xs = sorted(points)
    if R in points:
        return points[R]
    if R < xs[0]:
        return points[xs[0]]
    if len(xs) == 1:
        return points[xs[0]] * R / xs[0]
    if R > xs[-1]:
        x0, x1 = xs[-2], xs[-1]
        return points[x1] + (points[x1] - points[x0]) * (R - x1) / (x1 - x0)
    return float(np.interp(R, xs, [points[x] for x in xs]))


def rate_points(rows: Sequence[dict], device: str) -> dict[str, dict[int, float]]:
    """agent -> {R: seconds per update} on one device, from the throughput rows."""
    out: dict[str, dict[int, float]] = {}
    for r in rows:
        if r["device"] == device:
            out.setdefault(r["agent"], {})[int(r["runs"])] = float(r["s_per_update"])
    return out


def makespan(durations: Sequence[float], slots: int) -> float:
    """Wall time of jobs started longest first, each on the slot that frees up first."""
    free = [0.0] * max(1, slots)
    for d in sorted(durations, reverse=True):
        heapq.heapreplace(free, free[0] + d)
    return max(free)


def scenario(batches: Sequence[Batch], upd: Callable[[str, int], float], slots: int,
             work_factor: float) -> dict[str, float]:
    """Wall hours of every batch on ``slots`` processes; a batch's epoch is R x its runs' CPU work
    (x ``work_factor``) + its updates x ``upd(agent, R)`` seconds."""
    walls, upd_s = [], 0.0
    for b in batches:
        u = b.updates * upd(b.agent, b.runs)
        walls.append(b.startup_s + b.epochs * (b.runs * b.other_s * work_factor + u))
        upd_s += b.epochs * u
    return {"wall_h": makespan(walls, slots) / 3600, "longest_batch_h": max(walls) / 3600,
            "process_h": sum(walls) / 3600, "update_h": upd_s / 3600}


def table_scenario(batches: Sequence[Batch], slots: int) -> dict[str, float]:
    """What the cost table alone says: every run a solo CPU process of seconds_per_run."""
    walls = [b.table_run_s for b in batches for _ in range(b.runs)]
    return {"wall_h": makespan(walls, slots) / 3600, "longest_batch_h": max(walls) / 3600,
            "process_h": sum(walls) / 3600, "update_h": float("nan")}


def work_factor_from_epoch(epoch: dict | None, dev: dict[str, dict[int, float]],
                           work: dict[tuple[str, str], float]) -> float | None:
    """The CPU work per run-epoch of the measured GridDoorKey15 epoch (its time minus its updates at
    the measured rate) over benchmarks/cpu_work.csv's; None without a paper-sized epoch."""
    if not epoch or not epoch.get("paper_sized") or ("griddoorkey15", "dqn") not in work or "dqn" not in dev:
        return None
    n, R = epoch["updates_per_epoch"], epoch["runs"]
    measured = (epoch["epoch_s"] - n * time_at(dev["dqn"], R)) / R
    return measured / work[("griddoorkey15", "dqn")] if measured > 0 else None


def implied_updates(work: dict[tuple[str, str], float]) -> dict[str, float]:
    """'task/agent' -> milliseconds per 1-run CPU update that the cost table implies once the measured
    CPU work is taken off its epoch: a check that the two files agree with the updates timed here."""
    from a2.experiments.estimates import cost_row, read_cost_table  # needs no workflow extra

    table = read_cost_table(ROOT / "config" / "cost_table.csv")
    out = {}
    for (task, agent), other in work.items():
        row = cost_row(table, task, agent, "paper")
        if row is not None:
            lc = loop_config(task, "paper")
            out[f"{task}/{agent}"] = 1e3 * (row["seconds_per_epoch"] - other) / (
                lc.cycles * lc.episodes_per_cycle * lc.grad_steps_per_episode)
    return out


def projection(measured: dict[str, Any], slots: int, work_path: Path) -> dict[str, Any]:
    """Wall hours of the paper's runs on one machine of ``slots`` cores and one GPU, per batching
    and scenario (the printed assumptions say how)."""
    import yaml

    dev_name = measured["meta"]["device"]
    cpu, dev = rate_points(measured["throughput"], "cpu"), rate_points(measured["throughput"], dev_name)
    work = read_cpu_work(work_path)
    cont = measured.get("contention") or {}
    shared = {a: s / time_at(dev[a], cont["runs"]) for a, s in cont.get("s_per_update", {}).items()}
    factor = work_factor_from_epoch(measured.get("epoch"), dev, work)
    conf = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    out: dict[str, Any] = {"slots": slots, "work_factor": factor, "sharing": shared, "groupings": [],
                           "contention_procs": cont.get("procs", "-"), "contention_runs": cont.get("runs", "-"),
                           "implied_update_ms": implied_updates(work), "cpu_update_ms": {
                               a: 1e3 * time_at(p, 1) for a, p in cpu.items()}}
    for grouping, max_runs in ((conf.get("batch", "variant"), int(conf.get("batch_max_runs", 0))), ("none", 0)):
        batches, n_runs = paper_batches(grouping, max_runs, work, work_path)
        sc = {"cost table: solo runs on the CPU": table_scenario(batches, slots),
              "CPU only": scenario(batches, lambda a, R: time_at(cpu[a], R), slots, 1.0),
              f"{dev_name}, alone": scenario(batches, lambda a, R: time_at(dev[a], R), slots, 1.0)}
        if shared:
            sc[f"{dev_name}, shared"] = scenario(batches, lambda a, R: time_at(dev[a], R) * shared[a], slots, 1.0)
        if factor:
            sc[f"{dev_name}, {'shared, ' if shared else 'alone, '}CPU work as in the epoch"] = scenario(
                batches, lambda a, R: time_at(dev[a], R) * shared.get(a, 1.0), slots, factor)
        out["groupings"].append({"grouping": grouping, "max_runs": max_runs, "batches": len(batches),
                                 "runs": n_runs, "batch_sizes": sorted({b.runs for b in batches}), "scenarios": sc})
    return out


ASSUMPTIONS = """\
   assumptions:
   - runs: config/figures.yaml's panels x config/config.yaml's seeds, batched as the workflow batches
     them (config 'batch' and 'batch_max_runs'), or one run per process ('none')
   - {slots} processes at a time, one per core, one torch thread each; batches start longest first,
     each on the slot that frees up first; a batch takes start-up + epochs x its epoch
   - epoch of an R-run batch = R x the CPU work of one run besides its updates + 32,000 updates x the
     seconds per update of an R-run batch measured above (linear between the measured R)
   - CPU work of a run besides updates (env steps, acting, HER storage, replay sampling, tests) from
     benchmarks/cpu_work.csv (CPU seconds measured on the development box with nearly empty buffers),
     taken to be the same on this machine's cores and to grow linearly with R (acting's batching gain
     not counted); start-up and epochs from config/cost_table.csv
   - 'cost table': config/cost_table.csv's seconds per solo CPU run, every run its own process
   - 'alone': every process updates as fast as with the device to itself; 'shared': slower by the
     factor measured with {procs} processes updating at once at R = {runs_c}, for every R
   - 'CPU work as in the epoch': that CPU work x {factor}, the ratio found in the measured GridDoorKey15
     epoch (its time minus its updates at the rate above), for every task
   - not modelled: host memory (README 'Memory'), checkpoint writes, and the device saturating when the
     processes' summed update time ('update h') approaches wall h x {slots}"""


# ----------------------------------------------------------------------------- report

def describe(device: torch.device) -> dict[str, Any]:
    """What ran where: versions, the GPU, and the float32 settings the agreement depends on."""
    meta = {"device": device.type, "torch": torch.__version__, "cuda": torch.version.cuda,
            "python": sys.version.split()[0], "cpu_cores": mp.cpu_count(),
            "matmul_allow_tf32": bool(torch.backends.cuda.matmul.allow_tf32),
            "float32_matmul_precision": torch.get_float32_matmul_precision()}
    if device.type == "cuda":
        meta["gpu"] = torch.cuda.get_device_name(device)
    return meta


def print_agreement(rows: Sequence[dict]) -> None:
    """Part 1 as a table, with what its columns mean."""
    print("\n1. agreement: device against CPU, same initial weights, normalisers and replay batches")
    print(f"   {'agent':5} {'R':>3} {'steps':>5} {'max |dw|':>9} {'max |dl|':>9} {'update gap':>10} {'tol':>8} "
          f"{'loss gap':>9} {'tol':>8} {'f32-f64 u':>9} {'f32-f64 l':>9}  verdict")
    for r in rows:
        print(f"   {r['agent']:5} {r['runs']:3d} {r['steps']:5d} {r['max_weight_gap']:9.1e} {r['max_loss_gap']:9.1e} "
              f"{r['update_gap']:10.1e} {r['update_tol']:8.1e} {r['loss_gap']:9.1e} {r['loss_tol']:8.1e} "
              f"{r['f64_update_gap']:9.1e} {r['f64_loss_gap']:9.1e}  "
              + ("ok" if r["ok"] else "FAILS" + (" (initial weights differ)" if r["start_gap"] else "")))
    print("   max |dw|, |dl|: largest absolute difference of any weight (online, target, SAC's alpha) and loss;\n"
          "   update gap: per run |w_dev - w_cpu| / |w_cpu - w_start| (largest run);\n"
          "   loss gap: largest |dl| / mean |loss|;\n"
          "   f32-f64: the same two for CPU float32 against float64, the rounding scale; tol: 10x that (CPU: 0, bits)")


def print_throughput(rows: Sequence[dict], device: str) -> None:
    """Part 2: the device's rates beside the CPU's at every R."""
    print("\n2. stacked update throughput (numpy replay batch in, losses out; batch 128; CPU: one torch thread)")
    cpu = {(r["agent"], r["runs"]): r for r in rows if r["device"] == "cpu"}
    print(f"   {'agent':5} {'R':>3} {device + ' upd/s':>11} {'run-upd/s':>10} {'ms/upd':>8} "
          f"{'cpu upd/s':>10} {'run-upd/s':>10} {'ms/upd':>8} {'speed-up':>8} {'peak MB':>8}")
    for r in (x for x in rows if x["device"] == device):
        c = cpu[(r["agent"], r["runs"])]
        print(f"   {r['agent']:5} {r['runs']:3d} {r['updates_per_s']:11.1f} {r['run_updates_per_s']:10.0f} "
              f"{1e3 * r['s_per_update']:8.2f} {c['updates_per_s']:10.1f} {c['run_updates_per_s']:10.0f} "
              f"{1e3 * c['s_per_update']:8.2f} {c['s_per_update'] / r['s_per_update']:8.2f} {r['peak_device_mb']:8.0f}")


def print_contention(res: dict | None, rows: Sequence[dict], device: str) -> None:
    """Part 3: per agent, one update alone against one among many."""
    print("\n3. sharing the device")
    if not res or "error" in res:
        print("   not measured (--contention-procs 0)" if not res else f"   FAILED: {res['error']}")
        return
    alone = rate_points(rows, device)
    for name, s in res["s_per_update"].items():
        a = time_at(alone[name], res["runs"])
        print(f"   {name:5} R={res['runs']}: {1e3 * a:.2f} ms per update alone, {1e3 * s:.2f} ms with {res['procs']} "
              f"processes at once (x{s / a:.2f}); {res['procs'] * res['runs'] / s:,.0f} run-updates/s in all")


def print_epoch(ep: dict | None) -> None:
    """Part 4 in one line."""
    print("\n4. one paper epoch of GridDoorKey15 DQN (ADAE), a2.loop.Trainer")
    if not ep:
        print("   not measured (--epoch-cycles 0)")
        return
    how = f"extrapolated from {ep['cycles_run']} of 50 cycles" if ep["extrapolated"] else "all 50 cycles timed"
    size = "" if ep["paper_sized"] else (f", {ep['grad_steps_per_episode']} gradient steps per episode: "
                                          "not a paper epoch")
    print(f"   {ep['runs']} runs on {ep['device']}: {ep['epoch_s']:.1f} s per epoch ({how}{size}; first cycle "
          f"{ep['first_cycle_s']:.2f} s, then {ep['typical_cycle_s']:.2f} s per cycle, tests {ep['test_s']:.2f} s); "
          f"test success {', '.join(f'{x:.2f}' for x in ep['test_success'])}")


def print_projection(proj: dict | None, why_not: str = "") -> None:
    """Part 5: its assumptions, the consistency check of its inputs, one table per batching."""
    print(f"\n5. projection: every paper run on one machine of {proj['slots'] if proj else '-'} cores and one device")
    if not proj:
        print(f"   not computed: {why_not}")
        return
    f = proj["work_factor"]
    print(ASSUMPTIONS.format(slots=proj["slots"], procs=proj["contention_procs"], runs_c=proj["contention_runs"],
                             factor="- (no paper-sized epoch measured)" if f is None else f"{f:.2f}"))
    implied: dict[str, list[float]] = {}
    for pair, ms in proj["implied_update_ms"].items():
        implied.setdefault(pair.split("/")[1], []).append(ms)
    print("   check: the cost table's epochs less that CPU work leave 1-run CPU updates of "
          + ", ".join(f"{a} {min(v):.1f}-{max(v):.1f}" for a, v in implied.items()) + " ms;\n"
          "   timed above on this machine's CPU: "
          + ", ".join(f"{a} {v:.1f}" for a, v in proj["cpu_update_ms"].items()) + " ms")
    if proj["sharing"]:
        print("   sharing factors: " + ", ".join(f"{a} x{v:.2f}" for a, v in proj["sharing"].items()))
    for g in proj["groupings"]:
        print(f"   batching '{g['grouping']}': {g['runs']} runs in {g['batches']} batches of "
              f"{'/'.join(map(str, g['batch_sizes']))} runs")
        print(f"     {'scenario':46} {'wall h':>8} {'longest job h':>13} {'process h':>10} {'update h':>9}")
        for name, s in g["scenarios"].items():
            print(f"     {name:46} {s['wall_h']:8.1f} {s['longest_batch_h']:13.1f} {s['process_h']:10.0f} "
                  + (f"{s['update_h']:9.0f}" if s["update_h"] == s["update_h"] else f"{'-':>9}"))


# ----------------------------------------------------------------------------- main

def parse(argv: Sequence[str] | None) -> argparse.Namespace:
    """The flags; the defaults are the GPU machine's full size."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    add = p.add_argument
    add("--device", default="cuda", choices=("cuda", "cpu"), help="the device under test (default cuda)")
    add("--agents", default=",".join(AGENTS), help="comma list of dqn, ddpg, sac")
    add("--check-runs", type=int, default=5, help="R of the agreement check")
    add("--check-steps", type=int, default=4, help="gradient steps of the agreement check")
    add("--factor", type=float, default=10.0, help="device tolerance = this x the float32-float64 gap")
    add("--sizes", default="1,5,15,55", help="comma list of R for the throughput")
    add("--steps", type=int, default=100, help="timed updates per throughput point (at most)")
    add("--max-s", type=float, default=4.0, help="end a throughput point after this many seconds")
    add("--warmup", type=int, default=4, help="untimed updates before every timing")
    add("--contention-procs", type=int, default=16, help="processes updating at once (0: skip)")
    add("--contention-runs", type=int, default=5, help="R of each of them")
    add("--contention-steps", type=int, default=100, help="timed updates per process and agent")
    add("--epoch-cycles", type=int, default=50, help="cycles of the timed epoch (0: skip; < 50: extrapolated)")
    add("--epoch-grad-steps", type=int, default=40, help="gradient steps per episode of the epoch (paper: 40)")
    add("--epoch-runs", type=int, default=5, help="runs in the timed epoch's batch")
    add("--slots", type=int, default=16, help="processes at a time in the projection")
    add("--cpu-work-file", type=Path, default=CPU_WORK, help="CPU work per run-epoch the projection reads")
    add("--json", type=Path, help="also write every number to this file")
    add("--project-from", type=Path, help="only recompute the projection from an earlier --json file")
    add("--cpu-work", action="store_true", help="only measure the CPU work per pair into --cpu-work-file")
    add("--pairs", default="", help="with --cpu-work: comma list task:agent (default: the nine paper pairs)")
    return p.parse_args(argv)


def measure(a: argparse.Namespace, device: torch.device) -> dict[str, Any]:
    """Parts 1-4, each printed as it finishes."""
    agents = [x for x in a.agents.split(",") if x]
    meta = describe(device)
    print(f"bench_gpu: torch {meta['torch']} (CUDA {meta['cuda'] or '-'}), python {meta['python']}, "
          f"{meta['cpu_cores']} cores, device {device.type}" + (f" = {meta['gpu']}" if "gpu" in meta else "")
          + f"; TF32 matmul {'on' if meta['matmul_allow_tf32'] else 'off'}, "
          f"float32 matmul precision {meta['float32_matmul_precision']}", flush=True)
    out: dict[str, Any] = {"meta": meta, "args": {k: str(v) for k, v in vars(a).items()}}
    out["agreement"] = [agreement(n, device, a.check_runs, a.check_steps, a.factor) for n in agents]
    print_agreement(out["agreement"])
    devices = [device] + ([torch.device("cpu")] if device.type != "cpu" else [])
    sizes = [int(x) for x in a.sizes.split(",") if x]
    out["throughput"] = throughput(agents, sizes, devices, a.steps, a.warmup, a.max_s)
    print_throughput(out["throughput"], device.type)
    out["contention"] = None
    if a.contention_procs > 0:
        out["contention"] = contention(agents, a.contention_procs, a.contention_runs, device,
                                       a.contention_steps, a.warmup)
    print_contention(out["contention"], out["throughput"], device.type)
    out["epoch"] = paper_epoch(device, a.epoch_runs, a.epoch_cycles, a.epoch_grad_steps) if a.epoch_cycles > 0 else None
    print_epoch(out["epoch"])
    return out


def safe_projection(measured: dict[str, Any], slots: int, work_path: Path) -> tuple[dict | None, str]:
    """The projection, or None and why (the figure declaration needs PyYAML and jsonschema, maybe absent on a GPU box)."""
    try:
        return projection(measured, slots, work_path), ""
    except ImportError as e:
        return None, (f"{e}: reading config/figures.yaml needs PyYAML and jsonschema; copy the --json file back and run "
                      "bench_gpu.py --project-from FILE where they are installed")
    except (ValueError, KeyError) as e:
        return None, f"{type(e).__name__}: {e}"


def main(argv: Sequence[str] | None = None) -> int:
    """Exit 0 when every agent agrees, 1 when one does not (or the sharing run broke), 2 without CUDA."""
    a = parse(argv)
    if a.cpu_work:
        pairs = [tuple(x.split(":")) for x in a.pairs.split(",")] if a.pairs else PAIRS
        write_cpu_work(pairs, a.cpu_work_file)
        return 0
    if a.project_from:
        measured = json.loads(a.project_from.read_text())
    else:
        device = resolve_device(a.device)
        from a2.loop import flush_denormals

        flush_denormals()  # as a2 train does, before any tensor work
        torch.set_num_threads(1)
        measured = measure(a, device)
    measured["projection"], why = safe_projection(measured, a.slots, a.cpu_work_file)
    print_projection(measured["projection"], why)
    failed = [r["agent"] for r in measured["agreement"] if not r["ok"]]
    broken = "error" in (measured.get("contention") or {})
    print("\nverdict: " + (f"agreement FAILS for {', '.join(failed)}" if failed else "every agent agrees with the CPU")
          + ("; the sharing measurement failed" if broken else ""))
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps(measured, indent=1, default=str) + "\n")
        print(f"wrote {a.json}")
    return 1 if failed or broken else 0


if __name__ == "__main__":
    raise SystemExit(main())
