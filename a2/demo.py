"""Abstract demonstrations: the ordered subgoal list and the segmenting of a demonstrated episode.

An abstract demonstration is the list of subgoal indices ``[0, 1, ..., N-1]``. A
demonstrated episode starts on subgoal 0. When the active subgoal ``j`` is achieved at
transition ``t`` and ``j`` is not the last one, (1) a copy of the episode so far
(transitions ``0..t``) is kept, labelled with subgoal ``j``; (2) every transition so far
is relabelled with subgoal ``j+1``; (3) the episode goes on with ``j+1``. At the end the
episode so far (all transitions) is kept with the last active subgoal. Each kept copy is
one *segment*, stored as its own episode (HER runs per segment).

Relabelling uses per-step goal vectors, two per transition (the rule of the goal-env
contract, ``a2.envs.goal_env``): transition ``t`` (``s_t -> s_{t+1}``) labelled with
subgoal ``i`` gets as its *goal* ``subgoal_goals[i]`` built from ``s_t``, exactly the goal
vector the agent saw when it acted in ``s_t``, and as its *reward goal* the same subgoal
built from ``s_{t+1}``, the state its reward is judged on. The two differ only in the
entries the subgoal does not constrain (copied from the state), so the network never
trains on goals that carry the next state, and the reward (one L2 norm over the whole
goal vector, ``compute_reward(ag_{t+1}, reward_goal)``) ignores unconstrained entries.
Rewards and masks are recomputed when the segment is stored (``a2.buffer``).
"""

from __future__ import annotations

import numpy as np


def demo_segments(n_steps: int, switches: list[tuple[int, int]], last_label: int) -> list[tuple[int, int]]:
    """Segments of an episode of ``n_steps`` transitions as ``(end, label)`` pairs.

    ``switches`` lists ``(t, j)``: subgoal ``j`` was achieved at transition ``t`` and the
    episode switched to ``j+1``. Segment ``(end, label)`` is transitions ``[0, end)``
    labelled with subgoal ``label``. The last segment is the whole episode with the
    subgoal active at its end (``last_label``).
    """
    segs = [(t + 1, j) for t, j in switches]
    segs.append((int(n_steps), int(last_label)))
    return segs


class EpisodeRecorder:
    """Collects one episode step by step and cuts it into segments at the end."""

    def __init__(self, obs: dict[str, np.ndarray], subgoal_goals: np.ndarray) -> None:
        self.obs = [np.asarray(obs["observation"], np.float32)]
        self.ag = [np.asarray(obs["achieved_goal"], np.float32)]
        self.actions: list[np.ndarray] = []
        self.subgoal_goals = [np.asarray(subgoal_goals, np.float32)]
        """Goal vectors of every subgoal built from s_0 .. s_L (L + 1 entries)."""
        self.switches: list[tuple[int, int]] = []

    def __len__(self) -> int:
        return len(self.actions)

    def step(self, action, next_obs: dict[str, np.ndarray], subgoal_goals: np.ndarray) -> None:
        self.actions.append(np.asarray(action))
        self.obs.append(np.asarray(next_obs["observation"], np.float32))
        self.ag.append(np.asarray(next_obs["achieved_goal"], np.float32))
        self.subgoal_goals.append(np.asarray(subgoal_goals, np.float32))

    def switch(self, old_label: int) -> None:
        """Subgoal ``old_label`` was achieved by the last recorded transition."""
        self.switches.append((len(self.actions) - 1, int(old_label)))

    def segments(self, last_label: int) -> list[dict[str, np.ndarray]]:
        """The stored segments (see ``demo_segments``), each a dict for ``a2.buffer``."""
        if not self.actions:
            return []
        obs, ag = np.stack(self.obs), np.stack(self.ag)
        act, sg = np.stack(self.actions), np.stack(self.subgoal_goals)
        out = []
        for end, label in demo_segments(len(self.actions), self.switches, last_label):
            out.append({"obs": obs[: end + 1], "ag": ag[: end + 1], "action": act[:end],
                        "goal": sg[:end, label], "reward_goal": sg[1: end + 1, label],
                        "label": np.int64(label)})
        return out
