"""Abstract-demonstration segmenting of scripted episodes (exact segments, labels, rewards)."""

import numpy as np

from a2.config import LoopConfig, agent_config
from a2.demo import EpisodeRecorder, demo_segments
from a2.envs.toy import PointGridEnv
from a2.loop import Trainer


class FixedGrid(PointGridEnv):
    """5x5 grid, start (0,0), key (2,0) = subgoal 0, goal (2,2) = final subgoal 1."""

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed, options=options)
        self._cell = np.array([0, 0])
        self._pos = self._cell / self.size
        self._way, self._goal = np.array([2, 0]) / 5, np.array([2, 2]) / 5
        return self._obs(), self._info()


class Script:
    """Stub agent: plays a fixed action list, records the exploration parameters it got."""

    discrete = True
    cfg = agent_config("dqn")

    def __init__(self, actions):
        self.actions, self.i, self.seen = list(actions), 0, []

    def act(self, obs, goal, runs, explore, rngs):
        self.seen.extend(explore)
        a = self.actions[self.i % len(self.actions)]
        self.i += 1
        return [a]

    def update_normalizers(self, *a):
        pass


RIGHT, UP = 0, 2


def trainer_with(actions, eta=1.0, tau=None, T=12):
    tr = Trainer.solo(FixedGrid(max_episode_steps=T), "dqn", agent_config("dqn"),
                      LoopConfig(eta=eta, tau=tau, epochs=1, cycles=1, episodes_per_cycle=1,
                                 grad_steps_per_episode=0, test_episodes=0), seed=0)
    tr.agent = Script(actions)
    stored = []
    tr.runs[0].buffer.store_segment = lambda seg, fn, k, rng: stored.append(
        {**seg, "reward": fn(seg["ag"][1:], seg["reward_goal"])})
    return tr, stored


def rollout(tr, guide_upto, explore, train):
    """One episode of the single run (reset seed 0)."""
    return tr.rollout([0], [0], [guide_upto], explore, train)[0]


def test_demo_segments_pure():
    # subgoal 0 reached at transition 3, subgoal 1 at 7, episode of 10 ends on subgoal 2
    assert demo_segments(10, [(3, 0), (7, 1)], 2) == [(4, 0), (8, 1), (10, 2)]
    assert demo_segments(5, [], 0) == [(5, 0)]


def test_scripted_demonstrated_episode_is_cut_at_the_subgoals():
    tr, stored = trainer_with([RIGHT, RIGHT, UP, UP])
    res = rollout(tr, 1, True, True)
    assert res.success and res.steps == 4 and res.final_index == 1  # terminates on the goal
    assert len(stored) == 2
    s0, s1 = stored
    # segment 1: transitions 0..1 (key reached at transition 1) labelled with the key
    assert len(s0["action"]) == 2 and s0["label"] == 0
    np.testing.assert_allclose(s0["goal"], [[0.4, 0.0]] * 2)
    np.testing.assert_array_equal(s0["reward"], [-1, 0])
    # segment 2: the whole episode relabelled with the goal
    assert len(s1["action"]) == 4 and s1["label"] == 1
    np.testing.assert_allclose(s1["goal"], [[0.4, 0.4]] * 4)
    np.testing.assert_array_equal(s1["reward"], [-1, -1, -1, 0])
    np.testing.assert_allclose(s1["ag"][:, 0], [0, 0.2, 0.4, 0.4, 0.4])
    np.testing.assert_array_equal(s1["action"], [RIGHT, RIGHT, UP, UP])
    # the copy of the first part is left unchanged by the relabelling
    np.testing.assert_array_equal(s1["obs"][:3], s0["obs"])


def test_demo_that_never_reaches_the_first_subgoal_is_one_segment_on_subgoal_0():
    tr, stored = trainer_with([UP], T=5)
    res = rollout(tr, 1, True, True)
    assert not res.success and res.steps == 5
    assert len(stored) == 1 and stored[0]["label"] == 0 and len(stored[0]["action"]) == 5


def test_undemonstrated_episode_is_one_segment_on_the_final_goal():
    tr, stored = trainer_with([RIGHT, RIGHT, UP, UP])
    res = rollout(tr, None, True, True)
    assert res.success and len(stored) == 1 and stored[0]["label"] == 1
    np.testing.assert_array_equal(stored[0]["reward"], [-1, -1, -1, 0])


def test_exploration_parameter_follows_the_active_subgoal():
    tr, _ = trainer_with([RIGHT, RIGHT, UP, UP], tau=1.0)
    tr.runs[0].ae.update(np.array([0.8, 0.2]))  # eps = 0.05 + 0.95 (1 - S)
    rollout(tr, 1, True, True)
    eps = [p["eps"] for p in tr.agent.seen]
    np.testing.assert_allclose(eps, [0.05 + 0.95 * 0.2] * 2 + [0.05 + 0.95 * 0.8] * 2)
    tr.agent.seen.clear()
    rollout(tr, None, True, True)  # no demo: the final goal's entry
    np.testing.assert_allclose([p["eps"] for p in tr.agent.seen], [0.05 + 0.95 * 0.8] * 4)
    tr.agent.seen.clear()
    rollout(tr, 1, False, False)  # tests: no exploration
    assert all(p is None for p in tr.agent.seen)


def test_recorder_segments_hand_made():
    obs0 = {"observation": np.zeros(1), "achieved_goal": np.zeros(1)}
    rec = EpisodeRecorder(obs0, np.array([[9], [19], [29]], np.float32))  # built from s_0
    for t in range(6):
        o = {"observation": np.array([t + 1.0]), "achieved_goal": np.array([t + 1.0])}
        rec.step(np.array([t]), o, np.array([[10 + t], [20 + t], [30 + t]], np.float32))
        if t in (1, 3):
            rec.switch(0 if t == 1 else 1)
    segs = rec.segments(last_label=2)
    assert [len(s["action"]) for s in segs] == [2, 4, 6]
    assert [int(s["label"]) for s in segs] == [0, 1, 2]
    # goal: the label's subgoal built from s_t (what the agent saw); reward goal: from s_{t+1}
    np.testing.assert_array_equal(segs[0]["goal"][:, 0], [9, 10])
    np.testing.assert_array_equal(segs[0]["reward_goal"][:, 0], [10, 11])
    np.testing.assert_array_equal(segs[1]["goal"][:, 0], [19, 20, 21, 22])
    np.testing.assert_array_equal(segs[1]["reward_goal"][:, 0], [20, 21, 22, 23])
    np.testing.assert_array_equal(segs[2]["goal"][:, 0], [29, 30, 31, 32, 33, 34])
    np.testing.assert_array_equal(segs[2]["reward_goal"][:, 0], [30, 31, 32, 33, 34, 35])
    assert len(segs[2]["obs"]) == 7


def test_robot_transitions_store_the_goal_the_agent_acted_on():
    # ChestPush's final goal leaves the gripper free: its entries follow the state. The stored
    # goal of transition t must be the desired goal the agent saw in s_t, and the reward must
    # come from the goal rebuilt from s_{t+1} (unconstrained entries equal, never counted).
    from a2.envs import make

    tr = Trainer.solo(make("chestpush"), "ddpg", agent_config("ddpg"),
                      LoopConfig(epochs=1, cycles=1, episodes_per_cycle=1, grad_steps_per_episode=0,
                                 test_episodes=0), seed=0)
    seen, stored = [], []
    act = tr.agent.act
    tr.agent.act = lambda obs, goal, runs, explore, rngs: (seen.append(goal[0].copy()),
                                                          act(obs, goal, runs, explore, rngs))[1]
    tr.runs[0].buffer.store_segment = lambda seg, fn, k, rng: stored.append(seg)
    rollout(tr, None, True, True)
    (seg,) = stored
    np.testing.assert_array_equal(seg["goal"], np.stack(seen))
    np.testing.assert_array_equal(seg["reward_goal"][:, 4:7], seg["ag"][1:, 4:7])  # gripper of s_{t+1}
    assert not np.array_equal(seg["goal"][:, 4:7], seg["reward_goal"][:, 4:7])
