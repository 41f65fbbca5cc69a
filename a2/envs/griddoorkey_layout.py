"""GridDoorKey's geometry: the moves of its three actions, and its layouts.

A layout is where the agent (cell and heading), the key, the door (its row in the
splitting wall at ``x = size // 2``) and the green goal stand. ``draw_layout`` draws one as
the 2021 release drew it (the env does at every reset); ``check_layout`` refuses a
hand-made one that the world could not hold (``GridDoorKeyEnv.place``). Both the env and
its scripted solver (``griddoorkey_solver``) move by ``STEP``, so they agree on the world.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

LEFT, RIGHT, FORWARD = 0, 1, 2
STEP = ((1, 0), (0, 1), (-1, 0), (0, -1))
"""Cell offset of one forward move for each heading (minigrid's convention)."""


class Layout(NamedTuple):
    """One episode's layout: what ``GridDoorKeyEnv._layout`` draws into the grid."""

    agent_pos: tuple[int, int]
    agent_dir: int
    key_pos: tuple[int, int]
    door_y: int
    goal_pos: tuple[int, int]


def wall_x(size: int) -> int:
    """Column of the wall that splits a ``size`` x ``size`` grid into its two rooms."""
    return size // 2


def draw_layout(rng: np.random.Generator, size: int) -> Layout:
    """A random layout: agent and key on distinct cells of the left room, the door at any row
    of the wall, the goal in the release's box of the right room (module docstring of
    ``a2.envs.griddoorkey``)."""
    n, wx = size, wall_x(size)
    left_w, right_w, rows = wx - 1, n - 2 - wx, n - 2
    left_cells = left_w * rows
    # One call for all draws: door row, agent cell, key cell (distinct from the
    # agent's), heading and goal cell. Its order fixes every seed's episodes: keep it.
    goal_w, goal_h = max(right_w - 1, 1), max(rows - 2, 1)  # the release's goal box
    door_y, a, k, heading, goal = (
        int(v)
        for v in rng.integers(0, (rows, left_cells, left_cells - 1, 4, goal_w * goal_h))
    )
    if k >= a:
        k += 1
    return Layout(
        (1 + a % left_w, 1 + a // left_w),
        heading,
        (1 + k % left_w, 1 + k // left_w),
        1 + door_y,
        (wx + 1 + goal % goal_w, (2 if rows > 2 else 1) + goal // goal_w),
    )


def check_layout(size: int, layout: Layout, carrying_key: bool, door_open: bool) -> None:
    """Raise ValueError, naming the first thing wrong, unless ``layout`` fits a grid of ``size``.

    The agent and the key go in the left room (distinct cells, unless the key is carried),
    the door in the splitting wall, the goal in the right room; with the door open the agent
    may also stand in the doorway or the right room."""
    n, wx = size, wall_x(size)
    agent_pos, agent_dir, key_pos, door_y, goal_pos = layout

    def inside(p: tuple[int, int], lo: int, hi: int) -> bool:
        return lo <= p[0] <= hi and 1 <= p[1] <= n - 2

    if not 1 <= int(door_y) <= n - 2:
        raise ValueError(f"door_y must be in 1..{n - 2}, got {door_y}")
    if not inside(key_pos, 1, wx - 1):
        raise ValueError(f"the key must be in the left room (x 1..{wx - 1}), got {key_pos}")
    if not inside(goal_pos, wx + 1, n - 2):
        raise ValueError(f"the goal must be in the right room (x {wx + 1}..{n - 2}), got {goal_pos}")
    agent_ok = inside(agent_pos, 1, wx - 1) or (
        door_open and (inside(agent_pos, wx + 1, n - 2) or agent_pos == (wx, int(door_y)))
    )
    if not agent_ok or (agent_pos == key_pos and not carrying_key) or agent_pos == goal_pos:
        raise ValueError(f"agent cell {agent_pos} is not a free cell of this layout")
    if not 0 <= int(agent_dir) <= 3:
        raise ValueError(f"agent_dir must be 0..3, got {agent_dir}")
