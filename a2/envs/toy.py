"""Two tiny goal envs that follow the goal-env contract, for the learning core's tests.

Importing this module registers them as tasks ``pointgrid`` (DQN) and ``pointreach`` (DDPG,
SAC) of kind ``toy`` (``a2.envs.register_task``); they are not among the paper's tasks, so
``a2 train`` knows them only where this module was imported (the tests' ``conftest.py``, or
``A2_TASK_MODULES=a2.envs.toy`` for a subprocess). They learn in seconds: a first thing to
try the library on.

``PointReachEnv`` (continuous, for DDPG/SAC): a point in the unit square moves by
``0.1 * action``; subgoal 0 is a random waypoint, subgoal 1 (the final goal) a random
target. ``PointGridEnv`` (discrete, for DQN): an agent on an n x n grid moves with
4 actions; subgoal 0 is a "key" cell, subgoal 1 (final) a goal cell; the episode
terminates when the agent stands on the goal cell (as GridDoorKey does).
Both are cheap enough to learn in seconds.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from a2.envs import TaskSpec, register_task
from a2.envs.goal_env import GoalEnvMixin


class _TwoSubgoalEnv(GoalEnvMixin, gym.Env):
    n_subgoals = 2
    obs_dim = 2

    def _targets(self) -> np.ndarray:
        return np.stack([self._way, self._goal]).astype(np.float32)

    def subgoal_goal(self, i: int) -> np.ndarray:
        return self._targets()[self.check_goal_index(i)].copy()

    def _obs(self) -> dict[str, np.ndarray]:
        return {
            "observation": self._pos.astype(np.float32).copy(),
            "achieved_goal": self._pos.astype(np.float32).copy(),
            "desired_goal": self.subgoal_goal(self.goal_index),
        }

    def _info(self) -> dict[str, Any]:
        ach = bool(self.goal_achieved(self._pos, self.subgoal_goal(self.goal_index)))
        return {"is_success": float(ach), "subgoal_goals": self._targets()}

    def set_goal_index(self, i: int) -> dict[str, np.ndarray]:
        self.goal_index = self.check_goal_index(i)
        return self._obs()

    def _setup(self, max_episode_steps: int, distance_threshold: float, action_space: spaces.Space) -> None:
        """State shared by both toy envs (called from their constructors)."""
        self.max_episode_steps = int(max_episode_steps)
        self.distance_threshold = float(distance_threshold)
        self.action_space = action_space
        self.observation_space = self._space()
        self.goal_index = 1
        self._pos = np.zeros(2)
        self._way = np.zeros(2)
        self._goal = np.zeros(2)
        self._t = 0

    def _space(self) -> spaces.Dict:
        box = spaces.Box(-np.inf, np.inf, (2,), np.float32)
        return spaces.Dict({"observation": box, "achieved_goal": box, "desired_goal": box})


class PointReachEnv(_TwoSubgoalEnv):
    """Continuous 2-D point reaching: waypoint (subgoal 0) then target (final)."""

    def __init__(self, max_episode_steps: int = 20, distance_threshold: float = 0.1) -> None:
        self._setup(max_episode_steps, distance_threshold, spaces.Box(-1.0, 1.0, (2,), np.float32))

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        r = self.np_random
        self._pos, self._way, self._goal = (r.uniform(0.0, 1.0, 2) for _ in range(3))
        self._t = 0
        self.goal_index = self.check_goal_index((options or {}).get("goal_index", 1))
        return self._obs(), self._info()

    def step(self, action):
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        self._pos = np.clip(self._pos + 0.1 * a, 0.0, 1.0)
        self._t += 1
        obs = self._obs()
        reward = float(self.compute_reward(obs["achieved_goal"], obs["desired_goal"]))
        return obs, reward, False, self._t >= self.max_episode_steps, self._info()


class PointGridEnv(_TwoSubgoalEnv):
    """Discrete n x n grid: key cell (subgoal 0) then goal cell (final, terminates)."""

    MOVES = np.array([[1, 0], [-1, 0], [0, 1], [0, -1]])

    def __init__(self, size: int = 5, max_episode_steps: int = 12) -> None:
        self.size = int(size)
        self._setup(max_episode_steps, 1e-4, spaces.Discrete(4))
        self._cell = np.zeros(2, dtype=np.int64)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        cells = self.np_random.choice(self.size * self.size, 3, replace=False)
        xy = np.stack([cells % self.size, cells // self.size], axis=1)
        self._cell = xy[0].copy()
        self._pos = self._cell / self.size
        self._way, self._goal = xy[1] / self.size, xy[2] / self.size
        self._t = 0
        self.goal_index = self.check_goal_index((options or {}).get("goal_index", 1))
        return self._obs(), self._info()

    def step(self, action):
        self._cell = np.clip(self._cell + self.MOVES[int(action)], 0, self.size - 1)
        self._pos = self._cell / self.size
        self._t += 1
        obs = self._obs()
        reward = float(self.compute_reward(obs["achieved_goal"], obs["desired_goal"]))
        on_goal = bool(self.goal_achieved(self._pos, self._goal))
        return obs, reward, on_goal, (not on_goal) and self._t >= self.max_episode_steps, self._info()


TOY_TASKS = (
    TaskSpec("pointgrid", "a2/PointGrid-v0", "a2.envs.toy:PointGridEnv", {}, "", "toy", True,
             ("waypoint", "goal")),
    TaskSpec("pointreach", "a2/PointReach-v0", "a2.envs.toy:PointReachEnv", {}, "", "toy", False,
             ("waypoint", "goal")),
)
for _spec in TOY_TASKS:
    register_task(_spec)
