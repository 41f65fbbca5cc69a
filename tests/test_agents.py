"""The three agents: numpy acting path vs torch, exploration, target clipping, polyak, updates."""

import io

import numpy as np
import pytest
import torch
from gymnasium import spaces

from a2.agents import make_agent
from a2.config import agent_config
from a2.nets import MLP, polyak_update

torch.set_num_threads(1)
OBS, GOAL, ACT = 5, 3, 2


def agent(name, **over):
    space = spaces.Discrete(3) if name == "dqn" else spaces.Box(-1, 1, (ACT,), np.float32)
    return make_agent(name, OBS, GOAL, space, agent_config(name, **over))


def batch(name, n=128, seed=0):
    r = np.random.default_rng(seed)
    a = r.integers(0, 3, n) if name == "dqn" else r.uniform(-1, 1, (n, ACT)).astype(np.float32)
    return {"obs": r.normal(size=(n, OBS)).astype(np.float32),
            "next_obs": r.normal(size=(n, OBS)).astype(np.float32),
            "goal": r.normal(size=(n, GOAL)).astype(np.float32), "action": a,
            "reward": -(r.random(n) < 0.8).astype(np.float32), "mask": (r.random(n) < 0.8).astype(np.float32)}


def test_orthogonal_init_and_zero_biases():
    m = MLP(8, (16, 16), 4)
    for lin in m.linears:
        assert torch.all(lin.bias == 0)
        w = lin.weight.detach()
        small = w @ w.T if w.shape[0] <= w.shape[1] else w.T @ w
        torch.testing.assert_close(small, torch.eye(min(w.shape)), atol=1e-5, rtol=0)


def test_polyak_averaging():
    a, b = MLP(2, (3,), 1), MLP(2, (3,), 1)
    with torch.no_grad():
        for p in a.parameters():
            p.fill_(0.0)
        for p in b.parameters():
            p.fill_(1.0)
    polyak_update(a, b, 0.05)
    assert all(torch.allclose(p, torch.full_like(p, 0.05)) for p in a.parameters())
    polyak_update(a, b, 0.05)
    assert all(torch.allclose(p, torch.full_like(p, 0.05 + 0.95 * 0.05)) for p in a.parameters())


@pytest.mark.parametrize("name", ["dqn", "ddpg", "sac"])
def test_target_clipping(name):
    ag = agent(name)
    r = torch.tensor([0.0, -1.0, -1.0, 0.0])
    mask = torch.tensor([1.0, 1.0, 1.0, 0.0])
    v = torch.tensor([10.0, -100.0, -5.0, -100.0])
    torch.testing.assert_close(ag.target(r, mask, v), torch.tensor([0.0, -50.0, -1.0 - 0.98 * 5, 0.0]))


@pytest.mark.parametrize("name", ["dqn", "ddpg", "sac"])
def test_numpy_acting_agrees_with_torch_and_follows_updates(name):
    ag = agent(name)
    r = np.random.default_rng(1)
    ag.update_normalizers(r.normal(2, 3, (50, OBS)), r.normal(-1, 2, (50, GOAL)))
    for _ in range(3):
        ag.update(batch(name))  # the numpy views must see in-place updates
    ag.sync_acting()
    for _ in range(5):
        o, g = r.normal(size=OBS).astype(np.float32), r.normal(size=GOAL).astype(np.float32)
        x = torch.from_numpy(ag._x(o, g)[None])
        with torch.no_grad():
            if name == "dqn":
                ref = int(ag.q_targ(x).argmax())  # acts with the target network
                assert ag.act(o, g, None, r) == ref
                np.testing.assert_allclose(ag.np_q(ag._x(o, g)), ag.q_targ(x)[0].numpy(), atol=1e-5)
            elif name == "ddpg":
                np.testing.assert_allclose(ag.act(o, g, None, r), ag.actor_targ(x)[0].numpy(), atol=1e-5)
                np.testing.assert_allclose(ag.act(o, g, {"eps": 0.0, "sigma": 0.0}, r),
                                           ag.actor(x)[0].numpy(), atol=1e-5)
            else:
                mean, _ = ag.actor(x)
                np.testing.assert_allclose(ag.act(o, g, None, r), torch.tanh(mean)[0].numpy(), atol=1e-5)
                # Eq. 3 with S = 1: std scaled to 0 gives the deterministic action
                np.testing.assert_allclose(ag.act(o, g, {"std_scale": 0.0}, r),
                                           torch.tanh(mean)[0].numpy(), atol=1e-5)


def test_ddpg_epsilon_gaussian():
    ag = agent("ddpg")
    r = np.random.default_rng(0)
    o, g = np.zeros(OBS, np.float32), np.zeros(GOAL, np.float32)
    base = ag.act(o, g, {"eps": 0.0, "sigma": 0.0}, r)
    noisy = np.array([ag.act(o, g, {"eps": 0.0, "sigma": 0.05}, r) for _ in range(2000)])
    np.testing.assert_allclose((noisy - base).std(axis=0), 0.05, rtol=0.1)
    rand = np.array([ag.act(o, g, {"eps": 1.0, "sigma": 0.0}, r) for _ in range(2000)])
    assert rand.min() < -0.95 and rand.max() > 0.95 and abs(rand.mean()) < 0.05
    assert np.all(np.abs(noisy) <= 1.0)


def test_dqn_epsilon_greedy():
    ag = agent("dqn")
    r = np.random.default_rng(0)
    o, g = np.zeros(OBS, np.float32), np.zeros(GOAL, np.float32)
    greedy = ag.act(o, g, None, r)
    assert all(ag.act(o, g, {"eps": 0.0}, r) == greedy for _ in range(50))
    acts = [ag.act(o, g, {"eps": 1.0}, r) for _ in range(600)]
    assert np.bincount(acts, minlength=3).min() > 150


def test_sac_delayed_updates_and_alpha():
    ag = agent("sac")
    assert ag.alpha == pytest.approx(1.0) and ag.target_entropy == -ACT
    actor0 = [p.detach().clone() for p in ag.actor.parameters()]
    targ0 = [p.detach().clone() for p in ag.critic_targ.parameters()]
    out1 = ag.update(batch("sac"))
    assert "loss_actor" not in out1
    assert all(torch.equal(a, b) for a, b in zip(actor0, ag.actor.parameters()))
    assert all(torch.equal(a, b) for a, b in zip(targ0, ag.critic_targ.parameters()))
    assert ag.alpha == pytest.approx(1.0)
    out2 = ag.update(batch("sac", seed=1))
    assert "loss_actor" in out2 and ag.alpha != pytest.approx(1.0, abs=1e-6)
    assert not all(torch.equal(a, b) for a, b in zip(actor0, ag.actor.parameters()))


@pytest.mark.parametrize("name", ["dqn", "ddpg", "sac"])
def test_state_dict_roundtrip_gives_identical_updates(name):
    torch.manual_seed(0)
    a = agent(name)
    a.update(batch(name))
    buf = io.BytesIO()
    torch.save(a.state_dict(), buf)  # as the checkpoint does (optimiser state is shared otherwise)
    buf.seek(0)
    state = torch.load(buf, weights_only=False)
    b = agent(name)
    b.load_state_dict(state)
    rng_state = torch.get_rng_state()
    la = a.update(batch(name, seed=5))
    torch.set_rng_state(rng_state)
    lb = b.update(batch(name, seed=5))
    assert la == lb
    for (ka, ma), (kb, mb) in zip(a.modules().items(), b.modules().items()):
        for pa, pb in zip(ma.parameters(), mb.parameters()):
            assert torch.equal(pa, pb), ka
