"""The task registry (a2.envs.TASKS): one entry per task, consistent with the env it builds."""

import gymnasium as gym
import pytest

from a2.envs import PAPER_TASKS, TASKS, make


@pytest.mark.parametrize("task", list(TASKS))
def test_registry_entry_matches_its_env(task):
    spec = TASKS[task]
    env = make(task)
    try:
        u = env.unwrapped
        assert len(spec.subgoals) == u.n_subgoals, "one name per subgoal, in order"
        assert all(isinstance(n, str) and n for n in spec.subgoals)
        assert spec.discrete == isinstance(env.action_space, gym.spaces.Discrete)
        assert spec.kind in ("grid", "robot", "toy")
        assert spec.gym_id in gym.registry
    finally:
        env.close()


def test_paper_tasks_are_the_six_of_the_paper():
    assert PAPER_TASKS == ("griddoorkey15", "griddoorkey25", "griddoorkey35",
                           "chestpush", "chestpickandplace", "blockstack")


def _fresh_tasks(env_extra: dict) -> list[str]:
    """TASKS as a new interpreter sees it (no conftest there)."""
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "A2_TASK_MODULES"} | env_extra
    out = subprocess.run([sys.executable, "-c", "import a2.envs; print(' '.join(a2.envs.TASKS))"],
                         capture_output=True, text=True, env=env, timeout=120, check=True)
    return out.stdout.split()


def test_outside_the_tests_the_registry_holds_the_paper_tasks_only():
    assert _fresh_tasks({}) == list(PAPER_TASKS)


def test_modules_named_in_A2_TASK_MODULES_register_their_tasks():
    assert _fresh_tasks({"A2_TASK_MODULES": "a2.envs.toy"}) == [*PAPER_TASKS, "pointgrid", "pointreach"]


def test_a_second_task_under_a_taken_name_is_refused_and_the_same_one_is_harmless():
    from dataclasses import replace

    from a2.envs import register_task
    from a2.envs.toy import TOY_TASKS

    register_task(TOY_TASKS[0])  # again: nothing changes
    assert TASKS["pointgrid"] is TOY_TASKS[0]
    with pytest.raises(ValueError, match="registered already"):
        register_task(replace(TOY_TASKS[0], entry_point="elsewhere:Env"))
    assert "pointgrid" not in PAPER_TASKS
