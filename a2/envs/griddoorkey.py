"""GridDoorKey: minigrid's door-and-key world as a multi-goal task (docs/method.md section 7).

Layout of an ``N x N`` grid (``N`` counts the outer walls, any ``N >= 5``): a vertical
wall at ``x = N // 2`` splits it into two rooms and holds a locked door at a random
``y``. The agent (random cell and heading) and the key start in the left room, the
green goal lies in the right room, drawn as the 2021 release drew it: ``x`` in
``[N // 2 + 1, N - 3]`` and ``y`` in ``[2, N - 3]``, i.e. never in the right room's last
column nor in its top or bottom row. Everything is drawn again at every reset.

Three actions (minigrid's first three): 0 turn left, 1 turn right, 2 forward.
Forward onto the key picks it up and moves the agent into the key's cell; forward
into the locked door while carrying the key unlocks and opens it and moves the agent
into the doorway, all in one step. Without the key the door stays shut (forward is a
no-op, as into a wall). Forward onto the green goal ends the episode (``terminated``).

Observation (9 floats): agent x/N, y/N, heading (0 right, 1 down, 2 left, 3 up),
carrying key (0/1), door open (0/1), door x/N, y/N, key's original x/N, y/N.
Goal (2 floats): agent x/N, y/N. Subgoals: 0 the key's cell, 1 the door's cell,
2 the green goal (the final goal). A goal is reached only on its exact cell
(``distance_threshold = 1e-4``, far below the cell pitch ``1/N``).

Time limit T: 40, 50 and 70 steps for N = 15, 25 and 35 (the paper's values);
any other size gets ``max(20, 2 * N + 10)`` (e.g. 24 for N = 7, where the scripted
solver never needs more than about 21 steps; the rule gives the paper's 40 at N = 15).
The ``max_episode_steps`` keyword overrides it.

Speed: minigrid builds an egocentric image observation at every step and reset;
this env never does (the task only ever sees the 9-dim state), it keeps the agent,
key and door in plain Python ints and updates minigrid's ``Grid`` in place, so that
``render_mode="rgb_array"`` still draws the world with minigrid's own renderer.

Neighbours: ``griddoorkey_layout`` (the moves of the actions, drawing and checking layouts),
``griddoorkey_solver`` (the scripted solver).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from minigrid.core.grid import Grid
from minigrid.core.mission import MissionSpace
from minigrid.core.world_object import Door, Goal, Key
from minigrid.minigrid_env import MiniGridEnv

from a2.envs.goal_env import GoalEnvMixin
from a2.envs.griddoorkey_layout import FORWARD, LEFT, RIGHT, STEP, Layout, check_layout, draw_layout, wall_x
from a2.envs.griddoorkey_solver import GridDoorKeySolver

# The solver and the actions lived here before the split; they are still imported from here
# (the registry's solver path ``a2.envs.griddoorkey:GridDoorKeySolver``, the tests, users).
__all__ = ["FORWARD", "LEFT", "RIGHT", "GridDoorKeyEnv", "GridDoorKeySolver", "default_horizon"]

PAPER_HORIZONS = {15: 40, 25: 50, 35: 70}
"""T of the paper's three sizes."""

MISSION = "pick up the key, open the door, then get to the green goal"


def _mission() -> str:
    return MISSION  # a module-level function keeps the env picklable


def default_horizon(size: int) -> int:
    """T for a grid of ``size``: the paper's value where it has one, else ``max(20, 2N + 10)``."""
    return PAPER_HORIZONS.get(int(size), max(20, 2 * int(size) + 10))


class GridDoorKeyEnv(GoalEnvMixin, MiniGridEnv):
    """Door-key grid world behind the goal-env contract (see ``a2.envs.goal_env``)."""

    n_subgoals = 3
    distance_threshold = 1e-4
    obs_dim = 9
    goal_dim = 2

    def __init__(
        self,
        size: int = 15,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        highlight: bool = False,
        **kwargs: Any,
    ) -> None:
        size = int(size)
        if size < 5:
            raise ValueError(f"GridDoorKey needs size >= 5 (two rooms and a wall), got {size}")
        T = default_horizon(size) if max_episode_steps is None else int(max_episode_steps)
        if T < 1:
            raise ValueError(f"max_episode_steps must be >= 1, got {T}")
        super().__init__(
            mission_space=MissionSpace(mission_func=_mission),
            grid_size=size,
            max_steps=T,
            render_mode=render_mode,
            highlight=highlight,
            **kwargs,
        )
        # Exact-cell goals: the reward in ``step`` compares cells, which equals
        # ``compute_reward`` only while the threshold is below the cell pitch.
        assert self.distance_threshold < 1.0 / size
        self.size = size
        self.max_episode_steps = T
        self.wall_x = wall_x(size)
        self._inv = 1.0 / size
        self.action_space = spaces.Discrete(3)
        high = np.ones(self.obs_dim, dtype=np.float32)
        high[2] = 3.0
        goal_box = spaces.Box(0.0, 1.0, shape=(self.goal_dim,), dtype=np.float32)
        self.observation_space = spaces.Dict(
            {
                "observation": spaces.Box(np.zeros(self.obs_dim, np.float32), high, dtype=np.float32),
                "achieved_goal": goal_box,
                "desired_goal": goal_box,
            }
        )
        # The static part of the world (outer walls and the splitting wall) is built
        # once; each reset only moves the door, key and goal objects.
        self.grid = Grid(size, size)
        self.grid.wall_rect(0, 0, size, size)
        self.grid.vert_wall(self.wall_x, 0)
        self._wall = self.grid.get(self.wall_x, 1)
        self._door_obj = Door("yellow", is_locked=True)
        self._key_obj = Key("yellow")
        self._goal_obj = Goal()
        self._placed: list[tuple[int, int]] = []
        self.goal_index = self.n_subgoals - 1
        self.door_pos = self.key_pos = self.goal_pos = (-1, -1)
        self.carrying_key = False
        self.door_open = False
        self.step_count = 0

    # ------------------------------------------------------------------ reset
    def _gen_grid(self, width: int, height: int) -> None:
        """Draw a new random layout (minigrid's hook; ``reset`` calls it)."""
        self._layout(draw_layout(self.np_random, self.size))

    def place(
        self,
        agent_pos: tuple[int, int],
        agent_dir: int,
        key_pos: tuple[int, int],
        door_y: int,
        goal_pos: tuple[int, int],
        carrying_key: bool = False,
        door_open: bool = False,
    ) -> dict[str, np.ndarray]:
        """Set a hand-made layout in the current episode (tests, demos); returns the observation.

        The agent and the key go in the left room (distinct cells), the door in the
        splitting wall, the goal in the right room. ``carrying_key`` starts with the key
        already picked up (it stays drawn nowhere); ``door_open`` with the door open (the
        agent may then also stand in the doorway or the right room).
        Keeps the step count and the active goal.
        """
        agent_pos, key_pos, goal_pos = (tuple(int(v) for v in p) for p in (agent_pos, key_pos, goal_pos))
        layout = Layout(agent_pos, agent_dir, key_pos, door_y, goal_pos)
        check_layout(self.size, layout, carrying_key, door_open)
        self._layout(layout, carrying_key, door_open)
        return self._obs()

    def _layout(self, layout: Layout, carrying_key: bool = False, door_open: bool = False) -> None:
        agent_pos, agent_dir, key_pos, door_y, goal_pos = layout
        wx, g = self.wall_x, self.grid
        for x, y in self._placed:  # undo the previous layout's objects
            g.set(x, y, self._wall if x == wx else None)
        self.agent_pos = agent_pos
        self.agent_dir = int(agent_dir)
        self.key_pos = key_pos
        self.door_pos = (wx, int(door_y))
        self.goal_pos = goal_pos
        door = self._door_obj
        door.is_locked, door.is_open = not door_open, bool(door_open)
        for obj, pos in ((door, self.door_pos), (self._key_obj, key_pos), (self._goal_obj, goal_pos)):
            g.set(pos[0], pos[1], obj)
            obj.init_pos = obj.cur_pos = pos
        self._placed = [self.door_pos, key_pos, goal_pos]
        self.carrying_key = bool(carrying_key)
        self.door_open = bool(door_open)
        self.carrying = None
        if carrying_key:
            self.carrying = self._key_obj
            self._key_obj.cur_pos = (-1, -1)
            g.set(key_pos[0], key_pos[1], None)
        inv = self._inv
        goals = np.array(
            [[p[0] * inv, p[1] * inv] for p in (key_pos, self.door_pos, goal_pos)],
            dtype=np.float32,
        )
        goals.flags.writeable = False  # steps hand out copies
        self._goals = goals
        self._targets = (key_pos, self.door_pos, goal_pos)
        self._static = (door_y * inv, wx * inv, key_pos[0] * inv, key_pos[1] * inv)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        # gymnasium's seeding only: minigrid's reset would also build an image observation.
        super(MiniGridEnv, self).reset(seed=seed)
        goal_index = (options or {}).get("goal_index", self.n_subgoals - 1)
        self.goal_index = self.check_goal_index(goal_index)
        self._gen_grid(self.size, self.size)
        self.step_count = 0
        if self.render_mode == "human":
            self.render()
        return self._obs(), self._info()

    # ------------------------------------------------------------------- step
    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        if not self._placed:
            raise RuntimeError("call reset() before step()")
        a = int(action)
        if not 0 <= a <= 2:
            raise ValueError(f"GridDoorKey has actions 0 (left), 1 (right), 2 (forward); got {action!r}")
        self.step_count += 1
        terminated = False
        if a == FORWARD:
            x, y = self.agent_pos
            dx, dy = STEP[self.agent_dir]
            nx, ny = x + dx, y + dy
            n = self.size
            if nx == self.wall_x:
                if ny == self.door_pos[1]:
                    if self.door_open:
                        self.agent_pos = (nx, ny)
                    elif self.carrying_key:
                        self.door_open = True
                        self._door_obj.is_locked, self._door_obj.is_open = False, True
                        self.agent_pos = (nx, ny)
            elif 0 < nx < n - 1 and 0 < ny < n - 1:
                self.agent_pos = (nx, ny)
                if not self.carrying_key and (nx, ny) == self.key_pos:
                    self.carrying_key = True
                    self.carrying = self._key_obj
                    self._key_obj.cur_pos = (-1, -1)
                    self.grid.set(nx, ny, None)
                elif (nx, ny) == self.goal_pos:
                    terminated = True
        elif a == LEFT:
            self.agent_dir = (self.agent_dir - 1) % 4
        else:
            self.agent_dir = (self.agent_dir + 1) % 4
        truncated = self.step_count >= self.max_episode_steps
        # Exact-cell reward (equals compute_reward since the threshold is below 1/N).
        success = self.agent_pos == self._targets[self.goal_index]
        if self.render_mode == "human":
            self.render()
        return (
            self._obs(),
            0.0 if success else -1.0,
            terminated,
            truncated,
            {"is_success": 1.0 if success else 0.0, "subgoal_goals": self._goals.copy()},
        )

    # ---------------------------------------------------------------- contract
    def _obs(self) -> dict[str, np.ndarray]:
        inv = self._inv
        x, y = self.agent_pos[0] * inv, self.agent_pos[1] * inv
        door_y, door_x, key_x, key_y = self._static
        state = np.array(
            [x, y, self.agent_dir, self.carrying_key, self.door_open, door_x, door_y, key_x, key_y],
            dtype=np.float32,
        )
        return {
            "observation": state,
            "achieved_goal": state[:2].copy(),
            "desired_goal": self._goals[self.goal_index].copy(),
        }

    def _info(self) -> dict[str, Any]:
        success = self.agent_pos == self._targets[self.goal_index]
        return {"is_success": 1.0 if success else 0.0, "subgoal_goals": self._goals.copy()}

    def subgoal_goal(self, i: int) -> np.ndarray:
        return self._goals[self.check_goal_index(i)].copy()

    def set_goal_index(self, i: int) -> dict[str, np.ndarray]:
        self.goal_index = self.check_goal_index(i)
        return self._obs()
