"""The robot tasks (ChestPush, ChestPickAndPlace, BlockStack): contract, physics, solvers."""

from __future__ import annotations

import time

import numpy as np
import pytest

from a2.envs import make, make_solver
from a2.envs.rollout import RandomPolicy, run_episode

TASKS = ["chestpush", "chestpickandplace", "blockstack"]
DIMS = {  # (obs, goal, action, subgoals, threshold)
    "chestpush": (26, 7, 3, 3, 0.05),
    "chestpickandplace": (28, 8, 4, 4, 0.03),
    "blockstack": (41, 10, 4, 4, 0.03),
}


@pytest.fixture(scope="module", params=TASKS)
def task_env(request):
    env = make(request.param)
    yield request.param, env
    env.close()


def solver_run(env, task, seed, follow=False):
    """Run the solver for a whole episode; return per-step (obs, info) and the solver's phases."""
    u = env.unwrapped
    sol = make_solver(task, env)
    obs, info = env.reset(seed=seed, options={"goal_index": 0 if follow else u.n_subgoals - 1})
    sol.reset()
    trace = [(obs, info, sol.phase)]
    for _ in range(u.max_episode_steps):
        obs, r, term, trunc, info = env.step(sol.act(obs))
        trace.append((obs, info, sol.phase))
        if follow and r == 0 and u.goal_index < u.n_subgoals - 1:
            obs = u.set_goal_index(u.goal_index + 1)
        if term or trunc:
            break
    return trace


# ---------------------------------------------------------------- contract
def test_shapes_and_dtypes(task_env):
    task, env = task_env
    n_obs, n_goal, n_act, n_sub, thr = DIMS[task]
    u = env.unwrapped
    obs, info = env.reset(seed=0)
    assert u.n_subgoals == n_sub and u.distance_threshold == thr and u.max_episode_steps == 50
    assert env.action_space.shape == (n_act,)
    for key, n in (("observation", n_obs), ("achieved_goal", n_goal), ("desired_goal", n_goal)):
        assert obs[key].shape == (n,) and obs[key].dtype == np.float32
        assert env.observation_space[key].shape == (n,)
    assert info["subgoal_goals"].shape == (n_sub, n_goal)
    assert info["is_success"] in (0.0, 1.0)
    assert u.goal_index == n_sub - 1  # default: the final goal
    np.testing.assert_array_equal(obs["desired_goal"], info["subgoal_goals"][-1])
    obs, r, term, trunc, info = env.step(env.action_space.sample())
    assert obs["observation"].dtype == np.float32 and info["subgoal_goals"].shape == (n_sub, n_goal)


def test_set_goal_index_and_bad_index(task_env):
    _, env = task_env
    u = env.unwrapped
    obs, info = env.reset(seed=1, options={"goal_index": 0})
    assert u.goal_index == 0
    np.testing.assert_array_equal(obs["desired_goal"], info["subgoal_goals"][0])
    for i in range(u.n_subgoals):
        o = u.set_goal_index(i)
        np.testing.assert_array_equal(o["desired_goal"], u.subgoal_goal(i))
        np.testing.assert_array_equal(o["achieved_goal"], obs["achieved_goal"])
    assert not np.array_equal(u.subgoal_goal(0), u.subgoal_goal(u.n_subgoals - 1))
    for bad in (-1, u.n_subgoals):
        with pytest.raises(ValueError):
            u.set_goal_index(bad)
        with pytest.raises(ValueError):
            env.reset(seed=0, options={"goal_index": bad})


def test_truncation_at_T_and_override(task_env):
    task, env = task_env
    env.reset(seed=2)
    for t in range(1, 51):
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        assert not term
        assert trunc == (t == 50)
    short = make(task, max_episode_steps=3)
    short.reset(seed=0)
    assert [short.step(short.action_space.sample())[3] for _ in range(3)] == [False, False, True]
    short.close()


def test_compute_reward_batch_matches_single(task_env):
    _, env = task_env
    u = env.unwrapped
    rng = np.random.default_rng(0)
    obs, info = env.reset(seed=3)
    n = 64
    ach = obs["achieved_goal"] + rng.normal(0, 0.02, (n, u.goal_dim)).astype(np.float32)
    des = np.repeat(obs["desired_goal"][None], n, axis=0)
    des[: n // 2] = ach[: n // 2] + 0.5 * u.distance_threshold / np.sqrt(u.goal_dim)  # some achieved
    batch = u.compute_reward(ach, des, None)
    single = np.array([u.compute_reward(a, d, None) for a, d in zip(ach, des)])
    assert batch.shape == (n,)
    np.testing.assert_array_equal(batch, single)
    assert set(np.unique(batch)) <= {0.0, -1.0} and (batch == 0).any() and (batch == -1).any()
    _, r, _, _, info = env.step(np.zeros(env.action_space.shape, np.float32))
    assert r == info["is_success"] - 1.0


def test_same_seed_same_observations(task_env):
    task, env = task_env

    def run(e, seed):
        rng = np.random.default_rng(seed)
        seq = [e.reset(seed=seed)[0]["observation"]]
        for _ in range(25):
            seq.append(e.step(rng.uniform(-1, 1, e.action_space.shape).astype(np.float32))[0]["observation"])
        return np.array(seq)

    first = run(env, 11)
    run(env, 12)  # something else in between
    np.testing.assert_array_equal(first, run(env, 11))
    other = make(task)
    np.testing.assert_array_equal(first, run(other, 11))
    other.close()
    assert not np.array_equal(first[0], run(env, 13)[0])


def test_reset_is_fast(task_env):
    _, env = task_env
    env.reset(seed=0)
    t = time.perf_counter()
    for s in range(20):
        env.reset(seed=s)
    assert (time.perf_counter() - t) / 20 < 0.005


def test_render_rgb_array(task_env):
    task, _ = task_env
    env = make(task, render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (360, 480, 3) and img.dtype == np.uint8
    assert img.std() > 10  # not a blank frame
    env.close()


# ---------------------------------------------------------------- physics
def test_block_at_rest_stays_put(task_env):
    _, env = task_env
    u = env.unwrapped
    env.reset(seed=4)
    start = u.block_pos.copy()
    a = np.zeros(env.action_space.shape, np.float32)
    if a.shape[0] == 4:
        a[3] = -1.0  # keep the fingers open
    for _ in range(50):
        env.step(a)
    assert np.abs(u.block_pos - start).max() < 0.001


@pytest.mark.parametrize("task", ["chestpush", "chestpickandplace"])
def test_door_or_lid_stays_open_once_latched(task):
    env = make(task, max_episode_steps=80)
    u = env.unwrapped
    trace = solver_run(env, task, seed=5)
    pos = np.array([o["achieved_goal"][0] for o, _, _ in trace])
    opened = np.flatnonzero(pos >= u.chest_open - 0.002)
    assert opened.size, "the solver never opened the chest"
    assert (pos[opened[0]:] >= u.chest_open - 0.002).all()
    # a latched door / lid also resists being pushed back
    knob_dir = np.zeros(env.action_space.shape, np.float32)
    knob_dir[1] = -1.0
    for _ in range(15):
        obs, *_ = env.step(knob_dir)
    assert obs["achieved_goal"][0] >= u.chest_open - 0.002
    env.close()


@pytest.mark.parametrize("task,carry", [("chestpickandplace", {5}), ("blockstack", {3, 4, 13, 14})])
def test_grasped_block_is_not_dropped_while_carried(task, carry):
    env = make(task)
    u = env.unwrapped
    for seed in (0, 1, 2):
        trace = solver_run(env, task, seed)
        carried = 0
        for obs, info, phase in trace[1:]:
            if phase in carry:
                o = obs["observation"]
                grip, width = o[0:3], o[6]
                blocks = np.array([o[8 + 15 * k: 11 + 15 * k] for k in range(u.n_blocks)])
                dist = np.min(np.linalg.norm(blocks - grip, axis=1))
                assert dist < 0.02 and width > 0.02, (seed, phase, dist, width)
                carried += 1
        assert carried >= 3
    env.close()


def test_subgoal_flags_follow_the_solver(task_env):
    """Achieved flags flip on when the solver reaches a subgoal, in order, and never before."""
    task, env = task_env
    u = env.unwrapped
    for seed in (0, 1):
        trace = solver_run(env, task, seed, follow=True)
        flags = np.array([u.goal_achieved(o["achieved_goal"], info["subgoal_goals"]) for o, info, _ in trace])
        first = [int(np.argmax(flags[:, i])) if flags[:, i].any() else -1 for i in range(u.n_subgoals)]
        assert min(first) > 0, f"subgoal missed or achieved at reset: {first}"
        assert first == sorted(first), first
        assert flags[-1, -1]
        # the flag of a subgoal equals the distance test on the state's own goal vectors
        for o, info, _ in trace:
            d = np.linalg.norm(info["subgoal_goals"] - o["achieved_goal"], axis=1)
            np.testing.assert_array_equal(d <= u.distance_threshold + 1e-6,
                                          u.goal_achieved(o["achieved_goal"], info["subgoal_goals"]))


def test_subgoal_entries_copied_from_achieved(task_env):
    task, env = task_env
    u = env.unwrapped
    # which entries each subgoal prescribes (the rest mirror the achieved goal)
    cares = {
        "chestpush": [[0], [0, 4, 5, 6], [0, 1, 2, 3]],
        "chestpickandplace": [[0], [0, 4, 5, 6, 7], [0, 1, 2, 3, 4, 5, 6, 7], [0, 1, 2, 3, 4, 5, 6, 7]],
    }.get(task)
    obs, info = env.reset(seed=6)
    for _ in range(5):
        obs, *_, info = env.step(env.action_space.sample())
    g, ach = info["subgoal_goals"], obs["achieved_goal"]
    if cares is None:  # blockstack: depends on the drawn order
        a, b = int(u.order[0]), int(u.order[1])
        sa, sb = [3 * a, 3 * a + 1, 3 * a + 2], [3 * b, 3 * b + 1, 3 * b + 2]
        cares = [[6, 7, 8, 9], sa, sa + [6, 7, 8, 9], sa + sb]
        np.testing.assert_allclose(g[0, 6:9], u.block_pos[a], atol=1e-6)
        np.testing.assert_allclose(g[3, sb], u.tower + [0, 0, 0.03], atol=1e-6)
    for i, idx in enumerate(cares):
        free = [j for j in range(u.goal_dim) if j not in idx]
        np.testing.assert_array_equal(g[i, free], ach[free])


# ---------------------------------------------------------------- solvers
def test_solver_succeeds_and_random_does_not(task_env):
    task, env = task_env
    sol = make_solver(task, env)
    wins = sum(run_episode(env, sol, 100 + s).success for s in range(10))
    assert wins >= 9, f"{task}: scripted solver won {wins}/10"
    rand = RandomPolicy(env, seed=0)
    assert sum(run_episode(env, rand, 100 + s).success for s in range(10)) == 0


@pytest.mark.parametrize("task", TASKS)
def test_the_commanded_points_lead_is_observed(task):
    # the last 3 observation entries are the controller's target minus the gripper position:
    # 0 at reset, and after pushing one way the target runs ahead of the gripper (clearly so
    # at 0.04 s a step; at the default 0.2 s the gripper all but catches up within the step)
    env = make(task, n_substeps=20)
    try:
        obs, _ = env.reset(seed=0)
        np.testing.assert_allclose(obs["observation"][-3:], 0.0, atol=2e-3)
        a = np.zeros(env.action_space.shape, np.float32)
        a[2] = 1.0  # up
        obs, *_ = env.step(a)
        u = env.unwrapped
        np.testing.assert_allclose(obs["observation"][-3:], u._target - u.grip_pos, atol=1e-6)
        assert obs["observation"][-1] > 0.01  # the target leads upwards
    finally:
        env.close()


# ---------------------------------------------------------------- the control period
@pytest.mark.parametrize("task", TASKS)
def test_solver_succeeds_at_the_release_control_period(task):
    """At 100 substeps (0.2 s a step, the 2021 release's period) every solver still wins;
    ChestPush's used to stop pushing the door one step short of its latch, and it slid shut."""
    env = make(task, n_substeps=100)
    assert env.unwrapped.n_substeps == 100 and env.unwrapped.control_period == pytest.approx(0.2)
    sol = make_solver(task, env)
    wins = sum(run_episode(env, sol, 100 + s).success for s in range(5))
    env.close()
    assert wins >= 4, f"{task} at 100 substeps: scripted solver won {wins}/5"


def test_control_period_defaults_to_the_release_and_rejects_nonsense():
    env = make("chestpush")
    assert env.unwrapped.n_substeps == 100 and env.unwrapped.control_period == pytest.approx(0.2)
    env.close()
    env = make("chestpush", n_substeps=20)
    assert env.unwrapped.control_period == pytest.approx(0.04)
    env.close()
    with pytest.raises(ValueError, match="n_substeps"):
        make("chestpush", n_substeps=0)


def test_named_observation_parts_are_the_state_they_name(task_env):
    """The solvers read the observation by name (``observation_slices``), not by offset."""
    task, env = task_env
    u = env.unwrapped
    obs, _ = env.reset(seed=3)
    obs, *_ = env.step(np.full(env.action_space.shape, 0.5, np.float32))
    o, parts = obs["observation"], u.obs_slices
    np.testing.assert_allclose(o[parts["grip"]], u.grip_pos, atol=1e-6)
    for k in range(u.n_blocks):
        np.testing.assert_allclose(o[parts[f"block{k}"]], u.block_pos[k], atol=1e-6)
        np.testing.assert_allclose(o[parts[f"block{k}_rel"]], u.block_pos[k] - u.grip_pos, atol=1e-6)
    if u.has_chest:
        assert o[parts["chest_joint"]][0] == pytest.approx(u.joint_pos, abs=1e-6)
    if u.grasping:
        assert o[parts["width"]][0] == pytest.approx(u.width, abs=1e-6)
    np.testing.assert_allclose(o[parts["lead"]], u._target - u.grip_pos, atol=1e-6)
    assert sum(s.stop - s.start for s in parts.values()) == u.obs_dim
