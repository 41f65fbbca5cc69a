"""FIFO replay buffer and HER ('future', k = 4) relabelling at storage time, vectorised.

A *segment* is one stored episode (a demonstrated episode yields several, see
``a2.demo``). With L transitions, arrays are

    obs      (L+1, obs_dim)   states s_0 .. s_L
    ag       (L+1, goal_dim)  achieved goals of those states
    goal         (L, goal_dim)  desired goal of transition t as the agent saw it in s_t
    reward_goal  (L, goal_dim)  the same subgoal rebuilt from s_{t+1}, the reward's goal
                                (optional; defaults to ``goal``; see ``a2.demo``)
    action       (L, ...)       actions

HER rule (exact): transition t has ``m_t = L - 1 - t`` *later* transitions t' = t+1..L-1.
It gets ``min(k, m_t)`` relabelled copies, their goals the achieved goals ``ag[t'+1]``
(the state each later transition reached, a goal every entry of which is constrained,
so it is both the stored goal and the reward goal) of distinct t' drawn uniformly
without replacement. So the last transition gets none and the k-th-from-last gets k-1, etc.
Every copy is stored *in addition* to the original. Rewards and masks of originals and
copies come from the env's own ``compute_reward`` (never a hard-coded threshold);
mask = 1 - achieved ("terminate on achieve").
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

RewardFn = Callable[[np.ndarray, np.ndarray], np.ndarray]


def her_future_pairs(length: int, k: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (t, t') of the HER 'future' rule: t' > t distinct, min(k, L-1-t) of them per t.

    Returns two int arrays of equal length (t ascending, t' in random order per t).
    """
    L = int(length)
    if L < 2 or k <= 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    t = np.arange(L)[:, None]
    tp = np.arange(L)[None, :]
    keys = rng.random((L, L))
    keys[tp <= t] = 2.0  # earlier or same transitions sort last
    kk = min(k, L - 1)
    order = np.argsort(keys, axis=1, kind="stable")[:, :kk]
    valid = np.arange(kk)[None, :] < (L - 1 - np.arange(L))[:, None]
    rows = np.broadcast_to(t, order.shape)
    return rows[valid].astype(np.int64), order[valid].astype(np.int64)


def reward_and_mask(reward_fn: RewardFn, next_ag: np.ndarray, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sparse reward from the env and mask = 1 - achieved (reward 0 means achieved)."""
    r = np.asarray(reward_fn(next_ag, goal), dtype=np.float32).reshape(-1)
    return r, (r != 0.0).astype(np.float32)


def her_transitions(seg: dict[str, np.ndarray], reward_fn: RewardFn, k: int,
                    rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Originals followed by the HER copies of one segment, rewards/masks recomputed."""
    L = len(seg["action"])
    t_rel, t_fut = her_future_pairs(L, k, rng)
    idx = np.concatenate([np.arange(L), t_rel])
    relabelled = seg["ag"][t_fut + 1]
    goal = np.concatenate([seg["goal"], relabelled]).astype(np.float32)
    reward_goal = np.concatenate([seg.get("reward_goal", seg["goal"]), relabelled])
    next_ag = seg["ag"][idx + 1]
    reward, mask = reward_and_mask(reward_fn, next_ag, reward_goal)
    return {
        "obs": seg["obs"][idx].astype(np.float32),
        "next_obs": seg["obs"][idx + 1].astype(np.float32),
        "goal": goal,
        "action": seg["action"][idx],
        "reward": reward,
        "mask": mask,
    }


def transition_shapes(obs_dim: int, goal_dim: int, action_shape: tuple[int, ...],
                      action_dtype: Any) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """(shape of one row, dtype) of every stored field."""
    return {
        "obs": ((obs_dim,), np.dtype(np.float32)), "next_obs": ((obs_dim,), np.dtype(np.float32)),
        "goal": ((goal_dim,), np.dtype(np.float32)), "action": (tuple(action_shape), np.dtype(action_dtype)),
        "reward": ((), np.dtype(np.float32)), "mask": ((), np.dtype(np.float32)),
    }


class ReplayBuffer:
    """FIFO ring of transitions (obs, next_obs, goal, action, reward, mask), numpy-backed."""

    KEYS = ("obs", "next_obs", "goal", "action", "reward", "mask")

    def __init__(self, capacity: int, obs_dim: int, goal_dim: int,
                 action_shape: tuple[int, ...], action_dtype: Any = np.float32,
                 data: dict[str, np.ndarray] | None = None) -> None:
        """``data``: arrays of ``capacity`` rows to store into (``StackedReplay`` passes views of
        its block); by default the buffer allocates its own."""
        self.capacity = int(capacity)
        self.shapes = transition_shapes(obs_dim, goal_dim, action_shape, action_dtype)
        # np.zeros is lazily backed by the OS: a 1e6 buffer costs memory only once used
        self.data = data if data is not None else {k: np.zeros((self.capacity, *s), d)
                                                   for k, (s, d) in self.shapes.items()}
        self.ptr = 0
        self.size = 0

    def __len__(self) -> int:
        return self.size

    def add(self, batch: dict[str, np.ndarray]) -> None:
        n = len(batch["reward"])
        if n == 0:
            return
        if n > self.capacity:  # only the newest fit
            batch = {k: v[-self.capacity:] for k, v in batch.items()}
            n = self.capacity
        idx = (self.ptr + np.arange(n)) % self.capacity
        for k in self.KEYS:
            self.data[k][idx] = batch[k]
        self.ptr = int((self.ptr + n) % self.capacity)
        self.size = int(min(self.size + n, self.capacity))

    def store_segment(self, seg: dict[str, np.ndarray], reward_fn: RewardFn, k: int,
                      rng: np.random.Generator) -> int:
        """HER-expand one segment and store it; returns the number of stored transitions."""
        batch = her_transitions(seg, reward_fn, k, rng)
        self.add(batch)
        return len(batch["reward"])

    def sample(self, batch_size: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        out = {k: np.empty((batch_size, *s), d) for k, (s, d) in self.shapes.items()}
        self.sample_into(out, batch_size, rng)
        return out

    def draw(self, batch_size: int, rng: np.random.Generator) -> np.ndarray:
        """``batch_size`` row indices drawn uniformly from the filled part."""
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        return rng.integers(0, self.size, size=batch_size)

    def sample_into(self, out: dict[str, np.ndarray], batch_size: int, rng: np.random.Generator) -> None:
        """Draw ``batch_size`` indices uniformly from the filled part into the arrays ``out``."""
        idx = self.draw(batch_size, rng)
        for k in self.KEYS:
            np.take(self.data[k], idx, axis=0, out=out[k])

    def state_dict(self) -> dict[str, Any]:
        """Only the filled part is saved (ring order kept, ptr/size restore it)."""
        return {"ptr": self.ptr, "size": self.size, "capacity": self.capacity,
                "data": {k: v[: self.size].copy() for k, v in self.data.items()}}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if int(state["capacity"]) != self.capacity:
            raise ValueError("replay buffer capacity differs from the checkpoint")
        self.ptr, self.size = int(state["ptr"]), int(state["size"])
        for k, v in state["data"].items():
            self.data[k][: self.size] = np.asarray(v)


class StackedReplay:
    """The replay buffers of the R runs of a batch, kept in one block of memory.

    Each run still has its own ``ReplayBuffer`` (``buffers[r]``, a view of row r of the
    block: its own ring, size and checkpoint), and draws its indices with its own
    generator; but a batch for every run is then one gather per field instead of one per
    run and field, which is most of the per-run Python work of a batched gradient step.
    The rows gathered are exactly those ``buffers[r].sample`` would return."""

    def __init__(self, n_runs: int, capacity: int, obs_dim: int, goal_dim: int,
                 action_shape: tuple[int, ...], action_dtype: Any = np.float32) -> None:
        self.n_runs, self.capacity = int(n_runs), int(capacity)
        self.shapes = transition_shapes(obs_dim, goal_dim, action_shape, action_dtype)
        # lazily backed, as in ReplayBuffer: a run's rows cost memory only once it stores them
        self.block = {k: np.zeros((self.n_runs, self.capacity, *s), d) for k, (s, d) in self.shapes.items()}
        self.buffers = [ReplayBuffer(capacity, obs_dim, goal_dim, action_shape, action_dtype,
                                     data={k: v[r] for k, v in self.block.items()})
                        for r in range(self.n_runs)]

    def sample(self, batch_size: int, rngs: list[np.random.Generator]) -> dict[str, np.ndarray]:
        """One batch per run, stacked ``(R, B, ...)``; run r's indices from ``rngs[r]``."""
        R, B = self.n_runs, int(batch_size)
        idx = np.stack([buf.draw(B, rng) for buf, rng in zip(self.buffers, rngs)])
        flat = (idx + (np.arange(R) * self.capacity)[:, None]).reshape(-1)
        out = {}
        for k, (s, d) in self.shapes.items():
            rows = self.block[k].reshape(R * self.capacity, *s)  # a view: the block is contiguous
            out[k] = np.take(rows, flat, axis=0).reshape(R, B, *s)
        return out
