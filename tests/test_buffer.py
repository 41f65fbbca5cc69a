"""HER 'future' relabelling (k = 4) and the FIFO replay buffer, against hand-computed values."""

import numpy as np
import pytest

from a2.buffer import ReplayBuffer, StackedReplay, her_future_pairs, her_transitions


class Thresh:
    """The env's reward rule with its own threshold."""

    def __init__(self, thr):
        self.thr = thr

    def __call__(self, ag, g):
        d = np.linalg.norm(np.asarray(ag) - np.asarray(g), axis=-1)
        return (d <= self.thr).astype(np.float32) - 1.0


def segment(L=5):
    # 1-D achieved goals 0, 1, ..., L (state s_t achieves t); desired goal 10 everywhere
    ag = np.arange(L + 1, dtype=np.float32)[:, None]
    return {"obs": np.arange(L + 1, dtype=np.float32)[:, None] * 100, "ag": ag,
            "goal": np.full((L, 1), 10.0, np.float32), "action": np.arange(L, dtype=np.float32)[:, None]}


def test_future_goals_come_from_distinct_later_transitions():
    rng = np.random.default_rng(0)
    out = her_transitions(segment(5), Thresh(0.5), 4, rng)
    # 5 originals + 4 + 3 + 2 + 1 + 0 copies (t has min(4, L-1-t) later transitions)
    assert len(out["reward"]) == 15
    obs_t = out["obs"][5:, 0] / 100
    goals = out["goal"][5:, 0]
    expected = {0: {2, 3, 4, 5}, 1: {3, 4, 5}, 2: {4, 5}, 3: {5}}
    for t, gs in expected.items():
        got = goals[obs_t == t]
        assert sorted(got.tolist()) == sorted(gs)  # all distinct, all later achieved goals
    assert not np.any(obs_t == 4)  # the last transition gets no copy
    # originals untouched and first
    np.testing.assert_array_equal(out["goal"][:5, 0], 10.0)
    np.testing.assert_array_equal(out["next_obs"][:, 0], out["obs"][:, 0] + 100)


def test_rewards_and_masks_use_the_env_threshold():
    rng = np.random.default_rng(1)
    # threshold 0.5: next achieved goal t+1 never within 0.5 of a later one (>= t+2)
    out = her_transitions(segment(5), Thresh(0.5), 4, rng)
    assert np.all(out["reward"] == -1) and np.all(out["mask"] == 1)
    # threshold 1.0: the copy whose goal is ag[t+2] (one step further) is achieved
    out = her_transitions(segment(5), Thresh(1.0), 4, rng)
    t = out["obs"][:, 0] / 100
    near = out["goal"][:, 0] == t + 2
    assert np.all(out["reward"][near] == 0) and np.all(out["mask"][near] == 0)
    assert np.all(out["reward"][~near] == -1) and np.all(out["mask"][~near] == 1)


def test_k_distinct_draws_when_many_later_transitions():
    rng = np.random.default_rng(2)
    L = 30
    t, tp = her_future_pairs(L, 4, rng)
    for i in range(L):
        later = tp[t == i]
        assert len(later) == min(4, L - 1 - i)
        assert len(set(later.tolist())) == len(later)
        assert np.all(later > i)
    # uniform over the later ones: transition 0 picks each of 29 later ones ~ 4/29 of the time
    counts = np.zeros(L)
    for s in range(400):
        t, tp = her_future_pairs(L, 4, np.random.default_rng(s))
        counts += np.bincount(tp[t == 0], minlength=L)
    assert counts[0] == 0 and counts[1:].min() > 20


def test_short_segments():
    rng = np.random.default_rng(0)
    assert len(her_future_pairs(1, 4, rng)[0]) == 0
    assert len(her_future_pairs(0, 4, rng)[0]) == 0
    t, tp = her_future_pairs(3, 4, rng)
    assert sorted(zip(t.tolist(), tp.tolist())) == [(0, 1), (0, 2), (1, 2)]


def test_fifo_buffer_wraps_and_samples():
    buf = ReplayBuffer(10, 1, 1, (1,))
    def batch(lo, hi):
        x = np.arange(lo, hi, dtype=np.float32)[:, None]
        n = hi - lo
        return {"obs": x, "next_obs": x, "goal": x, "action": x,
                "reward": np.zeros(n, np.float32), "mask": np.ones(n, np.float32)}
    buf.add(batch(0, 7))
    buf.add(batch(7, 13))
    assert len(buf) == 10 and buf.ptr == 3
    assert sorted(buf.data["obs"][:, 0].tolist()) == list(range(3, 13))  # oldest 0..2 dropped
    s = buf.sample(64, np.random.default_rng(0))
    assert s["obs"].shape == (64, 1) and set(s["obs"][:, 0].tolist()) <= set(range(3, 13))
    state = buf.state_dict()
    buf2 = ReplayBuffer(10, 1, 1, (1,))
    buf2.load_state_dict(state)
    for k in buf.KEYS:
        np.testing.assert_array_equal(buf.data[k], buf2.data[k])
    assert (buf2.ptr, buf2.size) == (3, 10)


def test_empty_buffer_sample_errors():
    with pytest.raises(ValueError, match="empty"):
        ReplayBuffer(4, 1, 1, ()).sample(2, np.random.default_rng(0))


def test_originals_keep_the_acting_goal_and_are_rewarded_on_the_reward_goal():
    seg = segment(3)
    seg["goal"] = np.array([[0.0], [1.0], [2.0]], np.float32)  # built from s_t
    seg["reward_goal"] = np.array([[1.0], [2.0], [3.0]], np.float32)  # built from s_{t+1}
    out = her_transitions(seg, Thresh(0.1), 0, np.random.default_rng(0))
    np.testing.assert_array_equal(out["goal"][:, 0], [0, 1, 2])  # the network's input
    np.testing.assert_array_equal(out["reward"], [0, 0, 0])  # ag[t+1] == reward goal


def test_a_stacked_replay_draws_for_each_run_what_its_own_buffer_would():
    """One gather for all runs gives run r exactly the rows its buffer samples with its generator."""
    stack = StackedReplay(3, 20, 2, 1, ())
    for r, buf in enumerate(stack.buffers):
        n = 5 + 7 * r  # unequal sizes: each run draws within its own filled part
        x = 100.0 * r + np.arange(n, dtype=np.float32)
        buf.add({"obs": np.stack([x, -x], 1), "next_obs": np.stack([x + 1, -x], 1), "goal": x[:, None],
                 "action": np.arange(n, dtype=np.float32), "reward": -np.ones(n, np.float32),
                 "mask": np.ones(n, np.float32)})
    out = stack.sample(16, [np.random.default_rng(s) for s in (1, 2, 3)])
    assert out["obs"].shape == (3, 16, 2) and out["reward"].shape == (3, 16)
    for r, buf in enumerate(stack.buffers):
        alone = buf.sample(16, np.random.default_rng(r + 1))
        for k in buf.KEYS:
            np.testing.assert_array_equal(out[k][r], alone[k])
    # the buffers are views of the block: a run's stored rows are in its row of the block
    assert stack.block["goal"][2, :19, 0].tolist() == (200.0 + np.arange(19)).tolist()
    with pytest.raises(ValueError, match="empty"):
        StackedReplay(2, 4, 1, 1, ()).sample(2, [np.random.default_rng(0)] * 2)
