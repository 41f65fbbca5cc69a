"""The goal-env contract that every task of the project implements.

The learning core, the scripted solvers and the workflow only ever talk to a task
through this interface, so none of them needs to know which task it runs.

A goal env is a ``gymnasium.Env`` with these members (all on the unwrapped env):

Observation
    ``reset`` and ``step`` return a dict with three flat ``float32`` arrays:
    ``observation`` (the state, ``obs_dim``), ``achieved_goal`` (``goal_dim``, what the
    state achieves now) and ``desired_goal`` (``goal_dim``, the active goal).

Goals and subgoals
    A task has ``n_subgoals`` ordered subgoals; the last one (index ``n_subgoals - 1``)
    *is* the final goal of the task. ``goal_index`` says which one is active.
    The goal vector of a subgoal is rebuilt from the current state at every step: the
    entries a subgoal does not care about are copied from ``achieved_goal``.
    Learning uses one rule for these vectors: a transition ``s_t -> s_{t+1}`` is stored
    with the goal built from ``s_t`` (what the agent saw when it acted) and rewarded with
    the goal built from ``s_{t+1}`` (so the unconstrained entries never count); see
    ``a2.demo``.
    ``set_goal_index(i)`` makes subgoal ``i`` the desired goal (returns the new
    observation dict); ``reset(options={"goal_index": i})`` does the same at reset.
    Without it, reset activates the final goal.

Reward
    ``compute_reward(achieved_goal, desired_goal, info)`` works on single goals and
    on batches (leading axes are kept): 0 where the L2 distance over the whole goal
    vector is at most ``distance_threshold``, else -1. ``step`` returns the same value
    for the active goal. ``goal_achieved`` is the boolean twin of it.

Info
    ``info["is_success"]``: 1.0 when the active desired goal is achieved, else 0.0.
    ``info["subgoal_goals"]``: array ``(n_subgoals, goal_dim)``, the goal vector of every
    subgoal built from the state after this step (abstract demonstrations relabel
    with it). ``reset`` returns the same keys.

Episode end
    ``max_episode_steps`` is the task's T. The env truncates itself after T steps
    (no TimeLimit wrapper needed); every task's constructor takes a
    ``max_episode_steps`` keyword to override T (tests lift the limit with it). ``terminated`` is only ever True where the task
    itself ends an episode (GridDoorKey: stepping onto the green goal).
    An episode succeeds when the goal is achieved at its last step.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def goal_distance(achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
    """L2 distance over the last axis; works on single goals and batches."""
    diff = np.asarray(achieved_goal, dtype=np.float64) - np.asarray(desired_goal, dtype=np.float64)
    return np.sqrt(np.einsum("...i,...i->...", diff, diff))


class GoalEnvMixin:
    """Shared reward logic of the contract; tasks mix it into their gymnasium env.

    Subclasses set ``n_subgoals``, ``distance_threshold`` and ``max_episode_steps``
    and implement ``subgoal_goal(i)`` and ``set_goal_index(i)``.
    """

    n_subgoals: int
    distance_threshold: float
    max_episode_steps: int
    goal_index: int

    def goal_achieved(self, achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
        """True where the goal is within ``distance_threshold`` (vectorised)."""
        return goal_distance(achieved_goal, desired_goal) <= self.distance_threshold

    def compute_reward(
        self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any = None
    ) -> np.ndarray:
        """Sparse reward: 0 where achieved, -1 elsewhere (vectorised, float32)."""
        return self.goal_achieved(achieved_goal, desired_goal).astype(np.float32) - 1.0

    def subgoal_goal(self, i: int) -> np.ndarray:
        """Goal vector of subgoal ``i`` built from the current state."""
        raise NotImplementedError

    def set_goal_index(self, i: int) -> dict[str, np.ndarray]:
        """Activate subgoal ``i`` as the desired goal; return the new observation dict."""
        raise NotImplementedError

    def check_goal_index(self, i: int) -> int:
        if not 0 <= int(i) < self.n_subgoals:
            raise ValueError(
                f"goal_index {i} is out of range: this task has {self.n_subgoals} subgoals "
                f"(0..{self.n_subgoals - 1}, the last is the final goal)"
            )
        return int(i)
