"""The shared training loop: cycle structure, counters, RNG separation, determinism, resume."""

import io

import numpy as np
import torch

from a2.config import LoopConfig, agent_config
from a2.envs.point import PointReachEnv
from a2.loop import Trainer

torch.set_num_threads(1)


def make(agent="ddpg", seed=3, **over):
    cfg = dict(eta=0.5, tau=0.3, epochs=3, cycles=2, episodes_per_cycle=4, grad_steps_per_episode=3,
               test_episodes=2)
    cfg.update(over)
    return Trainer(PointReachEnv(max_episode_steps=6), agent, agent_config(agent), LoopConfig(**cfg), seed)


def strip(rows):
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


def test_cycle_structure_and_counters():
    tr = make()
    calls = []
    orig = tr.rollout

    def spy(seed, guide_upto, explore, train):
        if train:
            calls.append(guide_upto)
        return orig(seed, guide_upto, explore, train)

    tr.rollout = spy
    row = tr.run_epoch()
    # int(0.5 * 4) = 2 demonstrated episodes, the last two of each cycle, guided [0..N-1]
    assert calls == [None, None, 1, 1] * 2
    assert row["epoch"] == 1 and row["env_steps"] == 8 * 6 and row["grad_steps"] == 8 * 3
    cols = list(row)
    for c in ["test_success", "demo_success_0", "demo_success_1", "ae_rate_0", "ae_rate_1", "eps_0",
              "eps_1", "sigma_0", "sigma_1", "loss_critic", "loss_actor"]:
        assert c in cols


def test_ae_uses_demo_guided_tests():
    tr = make(tau=0.5)
    row = tr.run_epoch()
    np.testing.assert_allclose([row["ae_rate_0"], row["ae_rate_1"]],
                               [0.5 * row["demo_success_0"], 0.5 * row["demo_success_1"]])
    np.testing.assert_allclose(row["eps_1"], 0.2 * (1 - row["ae_rate_1"]))
    tr = make(tau=None)
    row = tr.run_epoch()
    assert np.isnan(row["ae_rate_0"]) and row["eps_0"] == 0.2 and row["sigma_1"] == 0.05


def test_tests_do_not_touch_the_training_stream():
    tr = make()
    tr.run_epoch()
    before = tr.rng.bit_generator.state
    tr.test()
    assert tr.rng.bit_generator.state == before


def test_same_seed_same_rows_and_resume_is_exact():
    for agent in ["ddpg", "sac"]:
        a, b = make(agent), make(agent)
        while not a.done():
            a.run_epoch()
        b.run_epoch()
        buf = io.BytesIO()
        torch.save(b.state_dict(), buf)
        buf.seek(0)
        torch.manual_seed(999)  # disturb the global stream: the checkpoint must restore it
        c = make(agent, seed=3)
        c.load_state_dict(torch.load(buf, weights_only=False))
        while not c.done():
            c.run_epoch()
        assert strip(a.rows) == strip(c.rows)
        d = make(agent)
        while not d.done():
            d.run_epoch()
        assert strip(a.rows) == strip(d.rows)
    e = make("ddpg", seed=4)
    e.run_epoch()
    assert strip(e.rows) != strip(a.rows[:1])
