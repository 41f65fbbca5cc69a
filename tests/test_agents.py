"""The three agents: numpy acting path vs torch, exploration, target clipping, polyak, updates,
stacked runs (per-run init, padding rule, per-run state)."""

import io

import numpy as np
import pytest
import torch
from gymnasium import spaces

from a2.agents import make_agent
from a2.config import agent_config
from a2.nets import PAD, StackedMLP, init_generators, polyak_update

torch.set_num_threads(1)
OBS, GOAL, ACT = 5, 3, 2
ONE = np.array([0])


def agent(name, seeds=(0,), **over):
    space = spaces.Discrete(3) if name == "dqn" else spaces.Box(-1, 1, (ACT,), np.float32)
    return make_agent(name, OBS, GOAL, space, agent_config(name, **over), list(seeds))


def batch(name, R=1, n=128, seed=0):
    r = np.random.default_rng(seed)
    a = r.integers(0, 3, (R, n)) if name == "dqn" else r.uniform(-1, 1, (R, n, ACT)).astype(np.float32)
    return {"obs": r.normal(size=(R, n, OBS)).astype(np.float32),
            "next_obs": r.normal(size=(R, n, OBS)).astype(np.float32),
            "goal": r.normal(size=(R, n, GOAL)).astype(np.float32), "action": a,
            "reward": -(r.random((R, n)) < 0.8).astype(np.float32),
            "mask": (r.random((R, n)) < 0.8).astype(np.float32)}


def act1(ag, o, g, explore, rng):
    return ag.act(o[None], g[None], ONE, [explore], [rng])[0]


def test_orthogonal_init_zero_biases_and_per_run_seeds():
    m = StackedMLP(init_generators([1, 2]), 8, (16, 16), 4)
    for w, b in zip(m.weights, m.biases):
        assert torch.all(b == 0) and b.shape[1] % PAD == 0
        for r in range(2):
            wr = w[r].detach()
            small = wr @ wr.T if wr.shape[0] <= wr.shape[1] else wr.T @ wr
            torch.testing.assert_close(small, torch.eye(min(wr.shape)), atol=1e-5, rtol=0)
    # run 1 of a batch is initialised exactly like the run with seed 2 alone
    alone = StackedMLP(init_generators([2]), 8, (16, 16), 4)
    assert all(torch.equal(a[1], b[0]) for a, b in zip(m.parameters(), alone.parameters()))
    assert not torch.equal(m.weights[0][0], m.weights[0][1])


@pytest.mark.parametrize("name", ["dqn", "ddpg", "sac"])
def test_every_per_run_block_is_a_multiple_of_pad(name):
    ag = agent(name, seeds=(0, 1))
    tensors = [p for m in ag.modules().values() for p in m.parameters()]
    tensors += [ag.log_alpha] if name == "sac" else []
    for p in tensors:
        assert p[0].numel() % PAD == 0, p.shape


def test_polyak_averaging():
    a, b = (StackedMLP(init_generators([0]), 2, (3,), 1) for _ in range(2))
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
    ag.update_normalizers(0, r.normal(2, 3, (50, OBS)), r.normal(-1, 2, (50, GOAL)))
    for _ in range(3):
        ag.update(batch(name))  # the numpy views must see in-place updates
    ag.sync_acting()
    for _ in range(5):
        o, g = r.normal(size=OBS).astype(np.float32), r.normal(size=GOAL).astype(np.float32)
        x = torch.from_numpy(ag._x(o[None], g[None], ONE)[None])
        with torch.no_grad():
            if name == "dqn":
                ref = ag.q_targ(x)[0, 0]  # acts with the target network
                assert act1(ag, o, g, None, r) == int(ref.argmax())
                np.testing.assert_allclose(ag.np_q(ag._x(o[None], g[None], ONE))[0], ref.numpy(), atol=1e-5)
            elif name == "ddpg":
                np.testing.assert_allclose(act1(ag, o, g, None, r), ag.actor_targ(x)[0, 0].numpy(), atol=1e-5)
                np.testing.assert_allclose(act1(ag, o, g, {"eps": 0.0, "sigma": 0.0}, r),
                                           ag.actor(x)[0, 0].numpy(), atol=1e-5)
            else:
                mean = torch.tanh(ag.actor(x)[0])[0, 0].numpy()
                np.testing.assert_allclose(act1(ag, o, g, None, r), mean, atol=1e-5)
                # Eq. 3 with S = 1: std scaled to 0 gives the deterministic action
                np.testing.assert_allclose(act1(ag, o, g, {"std_scale": 0.0}, r), mean, atol=1e-5)


def test_ddpg_epsilon_gaussian():
    ag = agent("ddpg")
    r = np.random.default_rng(0)
    o, g = np.zeros(OBS, np.float32), np.zeros(GOAL, np.float32)
    base = act1(ag, o, g, {"eps": 0.0, "sigma": 0.0}, r)
    noisy = np.array([act1(ag, o, g, {"eps": 0.0, "sigma": 0.05}, r) for _ in range(2000)])
    np.testing.assert_allclose((noisy - base).std(axis=0), 0.05, rtol=0.1)
    rand = np.array([act1(ag, o, g, {"eps": 1.0, "sigma": 0.0}, r) for _ in range(2000)])
    assert rand.min() < -0.95 and rand.max() > 0.95 and abs(rand.mean()) < 0.05
    assert np.all(np.abs(noisy) <= 1.0)


def test_dqn_epsilon_greedy():
    ag = agent("dqn")
    r = np.random.default_rng(0)
    o, g = np.zeros(OBS, np.float32), np.zeros(GOAL, np.float32)
    greedy = act1(ag, o, g, None, r)
    assert all(act1(ag, o, g, {"eps": 0.0}, r) == greedy for _ in range(50))
    acts = [act1(ag, o, g, {"eps": 1.0}, r) for _ in range(600)]
    assert np.bincount(acts, minlength=3).min() > 150


def test_acting_a_subset_of_runs_uses_each_runs_own_weights():
    ag = agent("ddpg", seeds=(0, 1, 2))
    o, g = np.ones((2, OBS), np.float32), np.ones((2, GOAL), np.float32)
    both = ag.act(o, g, np.array([2, 0]), [None, None], [None, None])
    assert np.array_equal(both[0], ag.act(o[:1], g[:1], np.array([2]), [None], [None])[0])
    assert np.array_equal(both[1], ag.act(o[:1], g[:1], np.array([0]), [None], [None])[0])
    assert not np.array_equal(both[0], both[1])


def test_sac_delayed_updates_and_alpha():
    ag = agent("sac")
    assert ag.alpha[0] == pytest.approx(1.0) and ag.target_entropy == -ACT
    actor0 = [p.detach().clone() for p in ag.actor.parameters()]
    targ0 = [p.detach().clone() for p in ag.critic_targ.parameters()]
    out1 = ag.update(batch("sac"))
    assert "loss_actor" not in out1
    assert all(torch.equal(a, b) for a, b in zip(actor0, ag.actor.parameters()))
    assert all(torch.equal(a, b) for a, b in zip(targ0, ag.critic_targ.parameters()))
    assert ag.alpha[0] == pytest.approx(1.0)
    out2 = ag.update(batch("sac", seed=1))
    assert "loss_actor" in out2 and ag.alpha[0] != pytest.approx(1.0, abs=1e-6)
    assert not all(torch.equal(a, b) for a, b in zip(actor0, ag.actor.parameters()))
    assert torch.all(ag.log_alpha[:, 1:] == 0)  # the padding never moves


@pytest.mark.parametrize("name", ["dqn", "ddpg", "sac"])
def test_run_state_roundtrip_gives_identical_updates(name):
    a = agent(name, seeds=(5, 6))
    a.update(batch(name, R=2))
    a.update(batch(name, R=2, seed=3))
    buf = io.BytesIO()
    torch.save(a.run_state(1), buf)  # as the checkpoint does: one run's slices only
    buf.seek(0)
    b = agent(name, seeds=(6,))
    b.load_run_state(0, torch.load(buf, weights_only=False))
    nb = batch(name, R=2, seed=5)
    la = a.update(nb)
    lb = b.update({k: v[1:] for k, v in nb.items()})
    assert all(np.array_equal(la[k][1:], lb[k]) for k in lb)
    for (ka, ma), (kb, mb) in zip(a.modules().items(), b.modules().items()):
        for pa, pb in zip(ma.parameters(), mb.parameters()):
            assert torch.equal(pa[1:], pb), ka


@pytest.mark.parametrize("shift", [-1.0, 1.0])
def test_ddpg_actor_loss_uses_the_smaller_critic(shift):
    """The actor climbs min(Q1, Q2), as released (on Q1 alone our ChestPush actor saturated)."""
    ag = agent("ddpg", seeds=(0, 1))
    with torch.no_grad():  # Q2 = Q1 + shift everywhere: the min is Q1 or Q1 - 1
        for w2, w1 in zip(ag.critic.q2.weights, ag.critic.q1.weights):
            w2.copy_(w1)
        for b2, b1 in zip(ag.critic.q2.biases, ag.critic.q1.biases):
            b2.copy_(b1)
        ag.critic.q2.biases[-1][:, 0] += shift
    x = torch.as_tensor(np.random.default_rng(0).normal(size=(2, 64, OBS + GOAL)), dtype=torch.float32)
    with torch.no_grad():
        q1 = ag.critic.q1(torch.cat([x, ag.actor(x)], dim=2)).squeeze(-1)
        got = ag.actor_loss(x)
    want = -(q1 + min(shift, 0.0)).mean(dim=1)
    assert got.shape == (2,)
    torch.testing.assert_close(got, want)
