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
