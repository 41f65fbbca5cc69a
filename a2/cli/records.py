"""What ``a2 train`` records about a run: its identity (what defines its results, compared on
every resume; built by ``a2.runs.identity``) and its ``run.json`` description, both from the
effective settings."""

from __future__ import annotations

import argparse
import platform
import sys
from typing import Any

from a2 import numerics
from a2.runs import identity as run_identity
from a2.runs.folder import RunFolder
from a2.runs.progress import WALL_COLUMNS
from a2.runs.provenance import batch_history, code_history, cpu_description, cpu_history, versions


def task_options(args: argparse.Namespace) -> dict[str, Any]:
    """Keyword arguments the run gives its task's env (``--substeps``; ``a2.runs.identity``)."""
    return run_identity.task_options(args.task, getattr(args, "substeps", None))


def run_loop_config(args: argparse.Namespace, spec):
    from a2.runs.budget import run_loop_config as task_loop_config

    return task_loop_config(args.task, args.scale, spec.eta, spec.tau, getattr(args, "epochs", None))


def identity(args: argparse.Namespace, spec) -> dict[str, Any]:
    """The run's identity from ``a2 train``'s flags (``a2.runs.identity.identity``)."""
    return run_identity.identity(args.task, args.agent, args.scale, spec.seed, spec.eta, spec.tau,
                                 getattr(args, "epochs", None), getattr(args, "substeps", None))


def run_info(args, f: RunFolder, trainer, loop_cfg, device: str, resumed: int, todo,
             here: dict[str, Any]) -> dict[str, Any]:
    """run.json of run ``f`` (``here``: the ``code_state`` of this start)."""
    import numpy as np

    from a2.config import agent_config, get_scale, to_dict

    u = trainer.runs[0].u
    cfg = run_loop_config(args, f.spec)
    here_cpu = cpu_description()
    return {
        "identity": f.ident,
        "task": args.task, "agent": args.agent, "eta": f.spec.eta, "tau": f.spec.tau, "seed": f.spec.seed,
        "adaptive_exploration": f.spec.tau is not None,
        "scale": args.scale, "scale_note": get_scale(args.scale).note, "epochs": cfg.epochs,
        "demo_episodes_per_cycle": cfg.n_demo_episodes(),
        "loop": to_dict(cfg), "agent_config": to_dict(agent_config(args.agent)),
        "env": {"n_subgoals": int(u.n_subgoals), "distance_threshold": float(u.distance_threshold),
                "max_episode_steps": int(u.max_episode_steps),
                "obs_dim": int(np.prod(u.observation_space["observation"].shape)),
                "goal_dim": int(np.prod(u.observation_space["desired_goal"].shape)),
                "action_space": repr(trainer.runs[0].env.action_space),
                **({"n_substeps": int(u.n_substeps), "control_period_s": float(u.control_period)}
                   if hasattr(u, "control_period") else {})},
        "success_rule": trainer.success_rule,
        "device": device, "threads": int(args.threads),
        "batch": {"size": len(todo), "runs": [str(x.path) for x in todo]},
        "batch_history": batch_history(f, resumed, [str(x.path) for x in todo]),
        "versions": versions(), "git_commit": here["git_commit"], "git_dirty": here["git_dirty"],
        "code_digest": here["code_digest"],
        "command": sys.argv, "host": platform.node(), "cpu": here_cpu, "numerics": numerics.describe(),
        "wall_columns": list(WALL_COLUMNS), "resumed_from_epoch": resumed,
        "code_history": code_history(f, resumed, here),
        "cpu_history": cpu_history(f, resumed, here_cpu),
    }
