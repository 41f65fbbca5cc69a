"""Adaptive exploration: Eqs. 1-4 and the per-agent parameters, against hand values."""

import math

import numpy as np
import pytest

from a2.config import agent_config
from a2.explore import (AdaptiveExploration, dqn_epsilon_decay, eq1_dqn_epsilon, eq2_ddpg_eps_sigma,
                        eq3_sac_std_scale, eq4_polyak_success)


def test_equations():
    S = np.array([0.0, 0.5, 1.0])
    np.testing.assert_allclose(eq1_dqn_epsilon(S), [1.0, 0.525, 0.05])
    eps, sig = eq2_ddpg_eps_sigma(S)
    np.testing.assert_allclose(eps, [0.2, 0.1, 0.0])
    np.testing.assert_allclose(sig, [0.05, 0.025, 0.0])
    np.testing.assert_allclose(eq3_sac_std_scale(S), [1.0, 0.5, 0.0])
    np.testing.assert_allclose(eq4_polyak_success([0.0, 0.5], [1.0, 0.0], 0.3), [0.3, 0.35])
    np.testing.assert_allclose(eq4_polyak_success([0.2, 0.5], [1.0, 0.0], 1.0), [1.0, 0.0])
    assert dqn_epsilon_decay(0) == pytest.approx(1.0)
    assert dqn_epsilon_decay(5e5) == pytest.approx(0.05 + 0.95 * math.exp(-1))


def rule(agent):
    """The agent's own exploration rule (Eqs. 1-3 live on the agent class)."""
    from gymnasium import spaces

    from a2.agents import make_agent

    space = spaces.Discrete(3) if agent == "dqn" else spaces.Box(-1, 1, (2,), np.float32)
    return make_agent(agent, 3, 2, space, agent_config(agent)).exploration


@pytest.mark.parametrize("agent", ["dqn", "ddpg", "sac"])
def test_ae_update_sequence(agent):
    ae = AdaptiveExploration(3, 0.3, rule(agent))
    np.testing.assert_array_equal(ae.S, 0.0)  # S_0 = 0
    ae.update(np.array([1.0, 0.5, 0.0]))
    np.testing.assert_allclose(ae.S, [0.3, 0.15, 0.0])
    ae.update(np.array([1.0, 1.0, 1.0]))
    S = np.array([0.51, 0.405, 0.3])
    np.testing.assert_allclose(ae.S, S)
    p = ae.params(env_steps=123456)
    if agent == "dqn":
        np.testing.assert_allclose(p["eps"], 0.05 + 0.95 * (1 - S))
    elif agent == "ddpg":
        np.testing.assert_allclose(p["eps"], 0.2 * (1 - S))
        np.testing.assert_allclose(p["sigma"], 0.05 * (1 - S))
    else:
        np.testing.assert_allclose(p["std_scale"], 1 - S)
    sel = ae.for_subgoal(1, 0)
    assert all(v == pytest.approx(p[k][1]) for k, v in sel.items())


@pytest.mark.parametrize("agent", ["dqn", "ddpg", "sac"])
def test_without_ae_the_defaults_hold(agent):
    ae = AdaptiveExploration(2, None, rule(agent))
    ae.update(np.array([1.0, 1.0]))  # ignored
    assert np.all(np.isnan(ae.reported_S()))
    p = ae.params(env_steps=250000)
    if agent == "dqn":
        np.testing.assert_allclose(p["eps"], 0.05 + 0.95 * math.exp(-0.5))
    elif agent == "ddpg":
        np.testing.assert_allclose(p["eps"], 0.2)
        np.testing.assert_allclose(p["sigma"], 0.05)
    else:
        np.testing.assert_allclose(p["std_scale"], 1.0)


def test_bad_tau():
    with pytest.raises(ValueError, match="tau"):
        AdaptiveExploration(2, 0.0, rule("dqn"))


def test_for_subgoal_follows_every_new_S():
    """With AE on, the parameters a subgoal selects are kept between env steps, but never past
    a change of S: an epoch's update (Eq. 4), a checkpoint loaded, or S set by hand."""
    calls = []

    def rule(S, env_steps, n):
        calls.append(env_steps)
        return {"eps": np.asarray(S) + 0.5} if S is not None else {"eps": np.full(n, env_steps / 10)}

    ae = AdaptiveExploration(2, 0.5, rule)
    assert ae.for_subgoal(1, 0) == {"eps": 0.5} and ae.for_subgoal(1, 7) == {"eps": 0.5}
    assert len(calls) == 1  # asked once for this S
    ae.update(np.array([0.0, 1.0]))
    assert ae.for_subgoal(1, 8) == {"eps": 1.0}
    ae.load_state_dict({"S": np.array([0.0, 0.2]), "tau": 0.5})
    assert ae.for_subgoal(1, 9) == {"eps": 0.7}
    ae.S = np.array([0.0, 0.4])
    assert ae.for_subgoal(1, 9) == {"eps": 0.9}
    ae.for_subgoal(1, 9)["eps"] = -1.0  # a caller's copy: changing it changes nothing kept
    assert ae.for_subgoal(1, 9) == {"eps": 0.9}
    off = AdaptiveExploration(2, None, rule)  # AE off: the defaults may decay, so never kept
    assert off.for_subgoal(0, 10) == {"eps": 1.0} and off.for_subgoal(0, 20) == {"eps": 2.0}
