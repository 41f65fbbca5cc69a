"""``a2 ceiling``: how often the scripted solver and random play reach a task's final goal.

Both run ``--episodes`` seeded episodes (seeds ``seed, seed + 1, ...``) on the final goal,
within the task's own time limit T, and count an episode as a success when the final
goal is achieved at its last step (the success the figures plot). The solver's share
is the ceiling line of a figure; random play is the floor. Works for every task behind
the goal-env contract (``a2.envs``); the result is one JSON object::

    {"task", "episodes", "seed", "solver_success", "random_success", "max_episode_steps"}
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from a2.files import write_json



def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--task", required=True, help="task short name, e.g. griddoorkey15")
    parser.add_argument("--episodes", type=int, default=200, help="episodes per policy (default 200)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode (default 0)")
    parser.add_argument("--out", required=True, type=Path, help="JSON file to write")


def ceiling(task: str, episodes: int = 200, seed: int = 0) -> dict[str, Any]:
    """Success shares of the task's scripted solver and of a seeded random policy."""
    from a2.envs import make, make_solver, task_spec
    from a2.envs.rollout import RandomPolicy, success_share

    task_spec(task)  # unknown names fail here with the list of valid ones
    if episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {episodes}")
    env = make(task)
    try:
        solver = make_solver(task, env)
        solver_success = success_share(env, solver, episodes, seed)
        random_success = success_share(env, RandomPolicy(env, seed), episodes, seed)
        return {
            "task": task,
            "episodes": int(episodes),
            "seed": int(seed),
            "solver_success": float(solver_success),
            "random_success": float(random_success),
            "max_episode_steps": int(env.unwrapped.max_episode_steps),
        }
    finally:
        env.close()


def check_task(task: str) -> str | None:
    """None when ``task`` can be built here, else a one-line reason (shared with ``a2 render``)."""
    import importlib

    from a2.envs import task_spec

    try:
        spec = task_spec(task)
    except ValueError as err:
        return str(err)
    if not spec.solver:
        return f"task {task!r} has no scripted solver; choose a task of the paper"
    for path in (spec.entry_point, spec.solver):
        module = path.partition(":")[0]
        try:
            importlib.import_module(module)
        except ModuleNotFoundError as err:
            if err.name and module.startswith(err.name):
                return f"task {task!r} is registered but its module {module!r} cannot be found (broken install?)"
            raise
    return None


def run(args: argparse.Namespace) -> int:
    problem = check_task(args.task)
    if problem is None and args.episodes < 1:
        problem = f"--episodes must be >= 1, got {args.episodes}"
    if problem is None:  # last, so that a bad flag above never leaves a folder behind
        from a2.files import file_problem

        problem = file_problem(args.out)
    if problem is not None:
        print(f"a2 ceiling: error: {problem}", file=sys.stderr)
        return 2
    result = ceiling(args.task, args.episodes, args.seed)
    write_json(args.out, result)
    print(
        f"{result['task']}: solver {result['solver_success']:.3f}, random {result['random_success']:.3f} "
        f"over {result['episodes']} episodes within T = {result['max_episode_steps']} -> {args.out}"
    )
    return 0
