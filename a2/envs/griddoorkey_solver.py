"""GridDoorKey's scripted solver: its ceiling and its demonstrations (``a2.envs.rollout``)."""

from __future__ import annotations

from collections import deque
from typing import Any

from a2.envs.griddoorkey_layout import FORWARD, LEFT, RIGHT, STEP


class GridDoorKeySolver:
    """Scripted solver: shortest action sequences (breadth-first search over cell and
    heading, with the env's three actions) to the key, then the door, then the goal.

    It reads the env's state (agent pose, what it carries, whether the door is open)
    and acts only through actions; the next target follows from that state, so it
    also works from any mid-episode state.
    """

    def __init__(self, env: Any) -> None:
        self.env = env.unwrapped
        self._plan: deque[tuple[tuple[int, int, int], int]] = deque()

    def reset(self) -> None:
        self._plan.clear()

    def target(self) -> tuple[int, int]:
        """The cell the solver heads for now."""
        e = self.env
        if not e.carrying_key:
            return e.key_pos
        if not e.door_open:
            return e.door_pos
        return e.goal_pos

    def act(self, obs: Any = None) -> int:
        e = self.env
        state = (e.agent_pos[0], e.agent_pos[1], e.agent_dir)
        if not self._plan or self._plan[0][0] != state:
            self._plan = deque(self.plan(state, self.target()))
        if not self._plan:  # already on the target (the episode has ended)
            return LEFT
        return self._plan.popleft()[1]

    def plan(self, start: tuple[int, int, int], target: tuple[int, int]) -> list[tuple[tuple[int, int, int], int]]:
        """Shortest list of (state before, action) from ``start`` into ``target``."""
        e = self.env
        n, wx = e.size, e.wall_x
        door = e.door_pos
        door_passable = e.door_open or e.carrying_key

        def free(x: int, y: int) -> bool:
            if not (0 < x < n - 1 and 0 < y < n - 1):
                return False
            if x == wx:
                return y == door[1] and door_passable
            if (x, y) == e.goal_pos:  # ends the episode: only as the target
                return target == e.goal_pos
            return True

        if start[:2] == target:
            return []
        parent: dict[tuple[int, int, int], tuple[tuple[int, int, int], int]] = {start: (start, -1)}
        queue = deque([start])
        while queue:
            s = queue.popleft()
            x, y, d = s
            dx, dy = STEP[d]
            moves = [((x, y, (d - 1) % 4), LEFT), ((x, y, (d + 1) % 4), RIGHT)]
            if free(x + dx, y + dy):
                moves.append(((x + dx, y + dy, d), FORWARD))
            for nxt, a in moves:
                if nxt in parent:
                    continue
                parent[nxt] = (s, a)
                if nxt[:2] == target:
                    path = []
                    while nxt != start:
                        prev, act = parent[nxt]
                        path.append((prev, act))
                        nxt = prev
                    return path[::-1]
                queue.append(nxt)
        raise RuntimeError(f"GridDoorKeySolver: no path from {start} to {target}")
