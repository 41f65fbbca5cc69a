"""``a2 train``: train one agent on one task; write progress.csv, run.json, resume after a kill.

    a2 train --task chestpush --agent ddpg --eta 0.75 --tau 0.3 --seed 11 --scale quick --out DIR

While training, one row per finished epoch goes to ``DIR/progress.partial.csv`` and the
full training state to ``DIR/checkpoint.pt`` (both written atomically after every epoch).
``DIR/progress.csv`` appears (atomic rename) only when every epoch is done, and the
checkpoint is then removed (``--keep-checkpoint`` keeps it). Rerunning the same command
after a kill resumes from the last checkpoint; rerunning a finished run exits 0 at once;
an output folder of a different configuration is an error (exit 2). Bad flags fail with
exit 2 before any work (e.g. DQN is for the grid tasks, DDPG/SAC for the robot tasks).

progress.csv columns (one row per epoch, N = number of subgoals, i = 0..N-1):
    epoch            epochs completed, 1..E
    env_steps        training env steps so far (tests not counted)
    grad_steps       gradient steps so far
    wall_s           wall-clock seconds of training so far (the only wall-clock column)
    test_success     final goal, no demonstrations, deterministic policy, K episodes
    demo_success_i   demonstration-guided ([0..i]) tests: subgoal i achieved at the last step
    ae_rate_i        polyak-averaged S_i after this epoch (Eq. 4); empty (NaN) without --tau
    eps_i            DQN: epsilon; DDPG: random-action probability } the exploration parameters
    sigma_i          DDPG: Gaussian noise std                       } for subgoal i after this
    std_scale_i      SAC: factor on the policy std                  } epoch's AE update
    loss_critic      mean critic (DQN: Q) loss over the epoch's gradient steps
    loss_actor       DDPG / SAC: mean actor loss (SAC: over its delayed steps)
    alpha            SAC: entropy temperature at the end of the epoch
    buffer_size      transitions in the replay buffer
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

GRID_TASKS = ("griddoorkey15", "griddoorkey25", "griddoorkey35")
ROBOT_TASKS = ("chestpush", "chestpickandplace", "blockstack")
TEST_TASKS = {
    "pointgrid": ("a2.envs.point:PointGridEnv", True),
    "pointreach": ("a2.envs.point:PointReachEnv", False),
}
"""Toy tasks of the learning core's tests (not part of the paper): name -> (entry, discrete)."""

WALL_COLUMNS = ("wall_s",)
"""Columns of progress.csv that depend on the wall clock (excluded from equality checks)."""


class UsageError(Exception):
    """A bad flag or a mismatching output folder: reported before any work, exit 2."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--task", required=True,
                   help=f"task: {', '.join(GRID_TASKS + ROBOT_TASKS)}")
    p.add_argument("--agent", required=True, help="dqn (grid tasks) | ddpg | sac (robot tasks)")
    p.add_argument("--eta", type=float, default=0.0,
                   help="share of demonstrated episodes per cycle in [0, 1]; 0 = vanilla (default 0)")
    p.add_argument("--tau", type=float, default=None,
                   help="adaptive-exploration rate tau_S in (0, 1]; omit for no adaptive exploration")
    p.add_argument("--seed", type=int, default=11, help="random seed (paper: 11 22 33 44 55)")
    p.add_argument("--scale", default="quick", help="budget: paper | quick | smoke (default quick)")
    p.add_argument("--out", required=True, help="output folder of this run")
    p.add_argument("--device", default="auto", help="auto | cpu | cuda (default auto)")
    p.add_argument("--threads", type=int, default=1, help="torch CPU threads (default 1)")
    p.add_argument("--epochs", type=int, default=None,
                   help="override the scale's number of epochs (short trials and tests)")
    p.add_argument("--keep-checkpoint", action="store_true",
                   help="keep DIR/checkpoint.pt after the run has finished")


# ---------------------------------------------------------------------------- validation


def validate(args: argparse.Namespace) -> None:
    from a2.config import SCALES

    task, agent = args.task, args.agent
    known = GRID_TASKS + ROBOT_TASKS + tuple(TEST_TASKS)
    if task not in known:
        raise UsageError(f"unknown --task {task!r}; choose one of: {', '.join(GRID_TASKS + ROBOT_TASKS)}")
    if agent not in ("dqn", "ddpg", "sac"):
        raise UsageError(f"unknown --agent {agent!r}; choose one of: dqn, ddpg, sac")
    discrete = task in GRID_TASKS or (task in TEST_TASKS and TEST_TASKS[task][1])
    if discrete and agent != "dqn":
        raise UsageError(f"--agent {agent} needs continuous actions but {task} has discrete ones; "
                         "use --agent dqn for grid tasks")
    if not discrete and agent == "dqn":
        raise UsageError(f"--agent dqn needs discrete actions but {task} has continuous ones; "
                         "use --agent ddpg or --agent sac for robot tasks")
    if not (isinstance(args.eta, float) and 0.0 <= args.eta <= 1.0):
        raise UsageError(f"--eta must be in [0, 1] (0 = vanilla), got {args.eta}")
    if args.tau is not None and not 0.0 < args.tau <= 1.0:
        raise UsageError(f"--tau must be in (0, 1], got {args.tau}; omit --tau to switch adaptive "
                         "exploration off")
    if args.scale not in SCALES:
        raise UsageError(f"unknown --scale {args.scale!r}; choose one of: {', '.join(SCALES)}")
    if args.device not in ("auto", "cpu", "cuda"):
        raise UsageError(f"unknown --device {args.device!r}; choose auto, cpu or cuda")
    if getattr(args, "epochs", None) is not None and args.epochs < 1:
        raise UsageError(f"--epochs must be at least 1, got {args.epochs}")
    if args.threads < 1:
        raise UsageError(f"--threads must be at least 1, got {args.threads}")


def resolve_device(name: str) -> str:
    import torch

    if name == "cuda" and not torch.cuda.is_available():
        raise UsageError("--device cuda asked for, but torch sees no CUDA GPU; use --device cpu or auto")
    if name == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    return name


def make_env(task: str):
    if task in TEST_TASKS:
        import importlib

        mod, _, cls = TEST_TASKS[task][0].partition(":")
        return getattr(importlib.import_module(mod), cls)()
    from a2.envs import make

    return make(task)


# ---------------------------------------------------------------------------- records


def run_loop_config(args: argparse.Namespace):
    from a2.config import loop_config

    over = {} if getattr(args, "epochs", None) is None else {"epochs": int(args.epochs)}
    return loop_config(args.task, args.scale, args.eta, args.tau, **over)


def identity(args: argparse.Namespace) -> dict[str, Any]:
    """Everything that defines the run's results (compared on resume)."""
    from a2.config import agent_config, get_scale, to_dict

    scale = get_scale(args.scale)
    return {
        "task": args.task, "agent": args.agent, "eta": args.eta, "tau": args.tau,
        "seed": args.seed, "scale": args.scale,
        "scale_budgets": {k: v for k, v in to_dict(scale).items() if k not in ("epochs", "note")},
        "loop": to_dict(run_loop_config(args)),
        "agent_config": to_dict(agent_config(args.agent)),
    }


def git_commit() -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).resolve().parent)
        return out.stdout.strip() or None if out.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):
        return None


def versions() -> dict[str, str]:
    import importlib.metadata as md

    out = {"python": platform.python_version()}
    for pkg in ("a2", "torch", "numpy", "gymnasium", "minigrid", "pybullet"):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def fmt(v: Any) -> str:
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    return str(v)


def rows_to_csv(rows: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    if rows:
        w = csv.writer(buf, lineterminator="\n")
        cols = list(rows[0])
        w.writerow(cols)
        for r in rows:
            w.writerow([fmt(r.get(c, float("nan"))) for c in cols])
    return buf.getvalue()


def atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def atomic_torch_save(obj: Any, path: Path) -> None:
    import torch

    tmp = path.with_name(path.name + ".tmp")
    torch.save(obj, tmp)
    os.replace(tmp, path)


# ---------------------------------------------------------------------------- run


def run(args: argparse.Namespace) -> int:
    try:
        return _run(args)
    except UsageError as e:
        print(f"a2 train: error: {e}", file=sys.stderr)
        return 2


def _run(args: argparse.Namespace) -> int:
    validate(args)
    out = Path(args.out)
    ident = identity(args)
    progress, partial = out / "progress.csv", out / "progress.partial.csv"
    ckpt_path, runjson = out / "checkpoint.pt", out / "run.json"

    if runjson.exists():
        try:
            old = json.loads(runjson.read_text()).get("identity")
        except (OSError, ValueError):
            old = None
        if old is not None and old != ident:
            diff = sorted(k for k in set(old) | set(ident) if old.get(k) != ident.get(k))
            raise UsageError(f"{out} holds a run of a different configuration (differs in: "
                             f"{', '.join(diff)}); use another --out or delete the folder")
    if progress.exists():
        print(f"a2 train: {out} is already finished ({progress.name} exists); nothing to do")
        return 0

    import numpy as np
    import torch

    torch.set_num_threads(int(args.threads))
    device = resolve_device(args.device)

    from a2.config import agent_config, get_scale, to_dict
    from a2.loop import Trainer

    scale = get_scale(args.scale)
    loop_cfg = run_loop_config(args)
    agent_cfg = agent_config(args.agent)
    env = make_env(args.task)
    u = env.unwrapped
    trainer = Trainer(env, args.agent, agent_cfg, loop_cfg, args.seed, device)

    resumed_from = 0
    if ckpt_path.exists():
        state = torch.load(ckpt_path, map_location="cpu", weights_only=False)
        if state.get("identity") != ident:
            raise UsageError(f"{ckpt_path} was written by a different configuration; use another "
                             "--out or delete the folder")
        trainer.load_state_dict(state["trainer"])
        resumed_from = trainer.epoch
        print(f"a2 train: resuming {out} after epoch {resumed_from}/{loop_cfg.epochs}", flush=True)

    out.mkdir(parents=True, exist_ok=True)
    info = {
        "identity": ident,
        "task": args.task, "agent": args.agent, "eta": args.eta, "tau": args.tau, "seed": args.seed,
        "adaptive_exploration": args.tau is not None,
        "scale": args.scale, "scale_note": scale.note, "epochs": loop_cfg.epochs,
        "demo_episodes_per_cycle": loop_cfg.n_demo_episodes(),
        "loop": to_dict(loop_cfg), "agent_config": to_dict(agent_cfg),
        "env": {"n_subgoals": int(u.n_subgoals), "distance_threshold": float(u.distance_threshold),
                "max_episode_steps": int(u.max_episode_steps),
                "obs_dim": int(np.prod(u.observation_space["observation"].shape)),
                "goal_dim": int(np.prod(u.observation_space["desired_goal"].shape)),
                "action_space": repr(env.action_space)},
        "device": device, "threads": int(args.threads),
        "versions": versions(), "git_commit": git_commit(),
        "command": sys.argv, "host": platform.node(),
        "wall_columns": list(WALL_COLUMNS), "resumed_from_epoch": resumed_from,
    }
    atomic_write(runjson, json.dumps(info, indent=2, sort_keys=False) + "\n")
    atomic_write(partial, rows_to_csv(trainer.rows))

    while not trainer.done():
        row = trainer.run_epoch()
        atomic_torch_save({"identity": ident, "trainer": trainer.state_dict()}, ckpt_path)
        atomic_write(partial, rows_to_csv(trainer.rows))
        print(f"epoch {row['epoch']}/{loop_cfg.epochs} test_success={row['test_success']:.3f} "
              f"env_steps={row['env_steps']} wall_s={row['wall_s']:.1f}", flush=True)

    os.replace(partial, progress)
    if not args.keep_checkpoint:
        ckpt_path.unlink(missing_ok=True)
    env.close()
    return 0
