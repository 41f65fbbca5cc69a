"""Seeded learning checks (no retries): each agent + HER masters a tiny goal task (>= 90%).

DQN: ``PointGridEnv`` (5x5 grid, key cell then goal cell, 4 moves, T = 12). DDPG and SAC:
``PointReachEnv`` (2-D point, waypoint then target, T = 20, threshold 0.1). GridDoorKey-5
itself needs more than a minute with DQN (about 60% after 16k gradient steps), so it is
not used here. Success is measured on the final goal without demonstrations, greedy policy.
"""

import pytest
import torch

from a2.config import LoopConfig, agent_config
from a2.envs.toy import PointGridEnv, PointReachEnv
from a2.loop import Trainer

torch.set_num_threads(1)


@pytest.mark.slow
@pytest.mark.parametrize("agent,env,eta,tau,epochs", [
    ("dqn", PointGridEnv, 0.5, 0.3, 3),
    ("ddpg", PointReachEnv, 0.0, None, 1),
    ("sac", PointReachEnv, 0.75, 0.3, 3),
])
def test_agent_masters_tiny_goal_task(agent, env, eta, tau, epochs):
    cfg = LoopConfig(eta=eta, tau=tau, epochs=epochs, cycles=4, episodes_per_cycle=8,
                     grad_steps_per_episode=20, test_episodes=10)
    tr = Trainer.solo(env(), agent, agent_config(agent), cfg, seed=11)
    while not tr.done():
        tr.run_epoch()
    tr.cfg = LoopConfig(test_episodes=100)
    final = tr.test().final[0]
    assert final >= 0.9, (agent, final, tr.runs[0].rows[-1])
