"""GridDoorKey: layout, mechanics, the goal-env contract and the scripted solver."""

from __future__ import annotations

import numpy as np
import pytest

from a2.envs import make, make_solver
from a2.envs.griddoorkey import FORWARD, LEFT, RIGHT, GridDoorKeyEnv, GridDoorKeySolver, default_horizon
from a2.envs.rollout import run_episode

SIZES = (15, 25, 35)


def fresh(size: int = 15, seed: int = 0, **kw) -> GridDoorKeyEnv:
    env = GridDoorKeyEnv(size=size, **kw)
    env.reset(seed=seed)
    return env


def forward(env):
    return env.step(FORWARD)


# --------------------------------------------------------------------------- layout
@pytest.mark.parametrize("size", (5, 6, 7, 8, 15, 25, 35))
def test_layout_rooms_and_rerandomisation(size):
    env = GridDoorKeyEnv(size=size)
    wx = size // 2
    layouts = set()
    for seed in range(60):
        env.reset(seed=seed)
        ax, ay = env.agent_pos
        kx, ky = env.key_pos
        dx, dy = env.door_pos
        gx, gy = env.goal_pos
        assert 1 <= ax < wx and 1 <= ay <= size - 2
        assert 1 <= kx < wx and 1 <= ky <= size - 2
        assert (ax, ay) != (kx, ky)
        assert dx == wx and 1 <= dy <= size - 2
        assert wx < gx <= size - 2 and 1 <= gy <= size - 2
        if size >= 7:  # the release's goal box: x in [N//2+1, N-3], y in [2, N-3]
            assert wx + 1 <= gx <= size - 3 and 2 <= gy <= size - 3
        assert 0 <= env.agent_dir <= 3
        # minigrid's grid matches: splitting wall with the door, key and goal objects
        for y in range(size):
            cell = env.grid.get(wx, y)
            assert cell is not None and cell.type == ("door" if y == dy else "wall")
        assert env.grid.get(kx, ky).type == "key"
        assert env.grid.get(gx, gy).type == "goal"
        assert env.grid.get(dx, dy).is_locked
        layouts.add((env.agent_pos, env.agent_dir, env.key_pos, env.door_pos, env.goal_pos))
    assert len(layouts) > (40 if size >= 7 else 25)  # drawn again at every reset


@pytest.mark.parametrize("size", (15, 25))
def test_goal_box_is_covered_exactly(size):
    # every cell of the release's goal box occurs, and no other cell does
    env = GridDoorKeyEnv(size=size)
    seen = set()
    for seed in range(4000):
        env.reset(seed=seed)
        seen.add(env.goal_pos)
    box = {(x, y) for x in range(size // 2 + 1, size - 2) for y in range(2, size - 2)}
    assert seen == box


def test_too_small_raises():
    with pytest.raises(ValueError, match="size >= 5"):
        GridDoorKeyEnv(size=4)


def test_horizons():
    assert [make(f"griddoorkey{n}").max_episode_steps for n in SIZES] == [40, 50, 70]
    assert default_horizon(7) == 24 and default_horizon(5) == 20
    assert make("griddoorkey15", max_episode_steps=123).max_episode_steps == 123


# ------------------------------------------------------------------- observations
def test_observation_dtype_shape_and_space():
    env = make("griddoorkey25")
    obs, info = env.reset(seed=3)
    for o in [obs] + [env.step(a)[0] for a in (0, 1, 2, 2, 2)]:
        assert set(o) == {"observation", "achieved_goal", "desired_goal"}
        assert o["observation"].shape == (9,) and o["observation"].dtype == np.float32
        assert o["achieved_goal"].shape == (2,) and o["achieved_goal"].dtype == np.float32
        assert o["desired_goal"].shape == (2,) and o["desired_goal"].dtype == np.float32
        assert env.observation_space.contains(o)
    assert env.action_space.n == 3
    assert set(info) >= {"is_success", "subgoal_goals"}


def test_observation_content():
    env = fresh(15, seed=5)
    n = 15
    obs = env.place((2, 3), 1, (4, 5), 9, (10, 11))
    expected = [2 / n, 3 / n, 1, 0, 0, 7 / n, 9 / n, 4 / n, 5 / n]
    np.testing.assert_allclose(obs["observation"], expected, rtol=1e-6)
    np.testing.assert_array_equal(obs["achieved_goal"], obs["observation"][:2])
    np.testing.assert_allclose(obs["desired_goal"], [10 / n, 11 / n], rtol=1e-6)  # final goal by default


# -------------------------------------------------------------------- mechanics
def test_turning():
    env = fresh()
    env.place((2, 2), 0, (5, 5), 3, (10, 10))
    pos = env.agent_pos
    dirs = [env.step(LEFT)[0]["observation"][2] for _ in range(4)]
    assert dirs == [3, 2, 1, 0]
    dirs = [env.step(RIGHT)[0]["observation"][2] for _ in range(4)]
    assert dirs == [1, 2, 3, 0]
    assert env.agent_pos == pos


def test_forward_moves_and_walls_block():
    env = fresh()
    env.place((1, 1), 0, (5, 5), 3, (10, 10))
    forward(env)
    assert env.agent_pos == (2, 1)
    env.place((1, 1), 3, (5, 5), 3, (10, 10))  # facing the outer wall
    forward(env)
    assert env.agent_pos == (1, 1)
    env.place((6, 7), 0, (5, 5), 3, (10, 10))  # facing the splitting wall, not the door
    forward(env)
    assert env.agent_pos == (6, 7)


def test_key_pickup_on_forward():
    env = fresh()
    env.reset(seed=1, options={"goal_index": 0})
    env.place((2, 4), 0, (3, 4), 6, (10, 10))
    assert env.grid.get(3, 4).type == "key"
    obs, reward, terminated, truncated, info = forward(env)
    assert env.agent_pos == (3, 4)  # moved into the key's cell
    assert env.carrying_key and obs["observation"][3] == 1.0
    assert env.grid.get(3, 4) is None and env.carrying is not None
    assert reward == 0.0 and info["is_success"] == 1.0  # subgoal 0 = key cell
    assert not terminated and not truncated
    # the key's original position stays in the state
    np.testing.assert_allclose(obs["observation"][7:9], [3 / 15, 4 / 15], rtol=1e-6)
    forward(env)
    obs, reward, *_ , info = env.step(LEFT)
    assert reward == -1.0 and info["is_success"] == 0.0  # left the key cell


def test_locked_door_stays_shut_without_key():
    env = fresh()
    env.place((6, 8), 0, (2, 2), 8, (10, 10))
    for _ in range(3):
        obs, reward, terminated, *_ = forward(env)
        assert env.agent_pos == (6, 8)
        assert not env.door_open and obs["observation"][4] == 0.0
        assert env.grid.get(7, 8).is_locked
    assert reward == -1.0 and not terminated


def test_door_opens_with_key_and_agent_enters_doorway():
    env = fresh()
    env.reset(seed=2, options={"goal_index": 1})
    env.place((6, 8), 0, (2, 2), 8, (10, 10), carrying_key=True)
    obs, reward, terminated, truncated, info = forward(env)
    assert env.agent_pos == (7, 8)  # in the doorway, one step
    assert env.door_open and obs["observation"][4] == 1.0
    door = env.grid.get(7, 8)
    assert door.is_open and not door.is_locked
    assert reward == 0.0 and info["is_success"] == 1.0  # subgoal 1 = door cell
    forward(env)
    assert env.agent_pos == (8, 8)  # through into the right room
    env.step(LEFT), env.step(LEFT)
    forward(env)
    assert env.agent_pos == (7, 8)  # the open door can be crossed back


def test_full_sequence_with_pickup_then_door():
    env = fresh()
    env.place((5, 8), 0, (6, 8), 8, (9, 8))
    forward(env)  # key
    assert env.carrying_key and env.agent_pos == (6, 8)
    forward(env)  # door
    assert env.door_open and env.agent_pos == (7, 8)
    forward(env)
    _, reward, terminated, truncated, info = forward(env)  # goal at (9, 8)
    assert env.agent_pos == (9, 8)
    assert terminated and not truncated and reward == 0.0 and info["is_success"] == 1.0


def test_goal_terminates_and_rewards_by_active_goal():
    for goal_index, expected in ((2, 0.0), (0, -1.0), (1, -1.0)):
        env = fresh()
        env.reset(seed=0, options={"goal_index": goal_index})
        env.place((9, 5), 1, (2, 2), 8, (9, 6), carrying_key=True, door_open=True)
        _, reward, terminated, truncated, info = forward(env)
        assert terminated and not truncated
        assert reward == expected and info["is_success"] == (1.0 if expected == 0 else 0.0)


def test_only_the_goal_terminates_and_truncation_at_T():
    env = make("griddoorkey35")
    env.reset(seed=4)
    rng = np.random.default_rng(0)
    for t in range(1, 71):
        _, _, terminated, truncated, _ = env.step(int(rng.integers(3)))
        if terminated:
            assert env.agent_pos == env.goal_pos
            break
        assert truncated == (t == 70)
    env = make("griddoorkey15", max_episode_steps=3)
    env.reset(seed=0)
    assert [env.step(LEFT)[3] for _ in range(3)] == [False, False, True]


def test_invalid_action_and_step_before_reset():
    env = GridDoorKeyEnv(size=7)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="actions"):
        env.step(3)
    with pytest.raises(ValueError, match="actions"):
        env.step(-1)
    assert env.step_count == 0  # a refused action is not a step
    env.step(np.int64(2))  # numpy integers are fine


# --------------------------------------------------------------- goal contract
def test_subgoal_goals_and_goal_switching():
    env = make("griddoorkey25")
    obs, info = env.reset(seed=8)
    n = 25
    expected = np.array([env.key_pos, env.door_pos, env.goal_pos], dtype=np.float64) / n
    np.testing.assert_allclose(info["subgoal_goals"], expected, rtol=1e-6)
    assert info["subgoal_goals"].shape == (3, 2) and info["subgoal_goals"].dtype == np.float32
    for i in range(3):
        np.testing.assert_array_equal(env.subgoal_goal(i), info["subgoal_goals"][i])
        o = env.set_goal_index(i)
        assert env.goal_index == i
        np.testing.assert_array_equal(o["desired_goal"], info["subgoal_goals"][i])
        o, _ = env.reset(seed=8, options={"goal_index": i})
        np.testing.assert_array_equal(o["desired_goal"], expected[i].astype(np.float32))
    o, _ = env.reset(seed=8)
    assert env.goal_index == 2
    with pytest.raises(ValueError, match="out of range"):
        env.set_goal_index(3)
    with pytest.raises(ValueError, match="out of range"):
        env.reset(options={"goal_index": -1})
    # every step returns a fresh copy: changing it does not touch the env
    _, _, _, _, info = env.step(LEFT)
    info["subgoal_goals"][:] = 0
    _, _, _, _, info2 = env.step(LEFT)
    np.testing.assert_allclose(info2["subgoal_goals"], expected, rtol=1e-6)


def test_compute_reward_batch_equals_per_sample_and_step_rewards():
    env = make("griddoorkey15", max_episode_steps=500)
    solver = make_solver("griddoorkey15", env)
    achieved, desired, rewards, success = [], [], [], []
    for seed in range(3):
        obs, _ = env.reset(seed=seed, options={"goal_index": 0})
        solver.reset()
        done = False
        while not done:
            obs, r, terminated, truncated, info = env.step(solver.act(obs))
            achieved.append(obs["achieved_goal"])
            desired.append(obs["desired_goal"])
            rewards.append(r)
            success.append(info["is_success"])
            if r == 0 and env.goal_index < 2:
                obs = env.set_goal_index(env.goal_index + 1)
            done = terminated or truncated
    achieved, desired = np.array(achieved), np.array(desired)
    batch = env.compute_reward(achieved, desired, None)
    single = np.array([env.compute_reward(a, d, None) for a, d in zip(achieved, desired)])
    assert batch.shape == (len(rewards),) and batch.dtype == np.float32
    np.testing.assert_array_equal(batch, single)
    np.testing.assert_array_equal(batch, rewards)
    np.testing.assert_array_equal(batch + 1, success)
    assert (batch == 0).sum() == 9  # three subgoals in each of three episodes
    # leading axes are kept
    grid = env.compute_reward(achieved[:6].reshape(2, 3, 2), desired[:6].reshape(2, 3, 2), None)
    assert grid.shape == (2, 3)
    # the neighbouring cell is not the goal: exact-cell threshold
    g = np.array([3 / 15, 4 / 15], np.float32)
    assert env.compute_reward(g, g, None) == 0.0
    assert env.compute_reward(g + np.float32(1 / 15) * np.array([1, 0], np.float32), g, None) == -1.0


# ---------------------------------------------------------------- determinism
def test_same_seed_identical_episode():
    def episode(seed):
        env = make("griddoorkey25")
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(99)
        out = [obs["observation"]]
        for _ in range(50):
            obs, r, term, trunc, _ = env.step(int(rng.integers(3)))
            out.append(np.append(obs["observation"], [r, term, trunc]))
            if term or trunc:
                break
        return np.concatenate(out)

    np.testing.assert_array_equal(episode(7), episode(7))
    assert not np.array_equal(episode(7)[:9], episode(8)[:9])


# ---------------------------------------------------------------------- solver
@pytest.mark.parametrize("size", SIZES + (5, 7))
def test_solver_always_reaches_final_goal_without_time_limit(size):
    env = make("griddoorkey15", size=size, max_episode_steps=10_000)
    solver = make_solver("griddoorkey15", env)
    assert isinstance(solver, GridDoorKeySolver)
    for seed in range(100):
        ep = run_episode(env, solver, seed, follow_subgoals=seed % 2 == 0)
        assert ep.success, (size, seed)
        key, door, goal = ep.subgoals_reached
        assert 0 < key < door < goal == ep.steps  # in order, ends on the goal
        assert env.agent_pos == env.goal_pos


def test_solver_plans_are_shortest():
    env = fresh(15)
    solver = GridDoorKeySolver(env)
    env.place((2, 2), 0, (5, 2), 8, (10, 10))
    assert [a for _, a in solver.plan((2, 2, 0), (5, 2))] == [FORWARD] * 3
    env.place((2, 2), 2, (5, 2), 8, (10, 10))
    assert len(solver.plan((2, 2, 2), (5, 2))) == 5  # turn twice, three forwards


def test_solver_within_T_on_paper_sizes():
    # not a ceiling of 1 (T is tight), but the solver must usually make it
    for size, floor in ((15, 0.9), (25, 0.6), (35, 0.6)):
        env = make(f"griddoorkey{size}")
        solver = make_solver(f"griddoorkey{size}", env)
        wins = sum(run_episode(env, solver, s).success for s in range(50))
        assert wins / 50 >= floor, size


# ---------------------------------------------------------------------- render
def test_rgb_array_render():
    env = GridDoorKeyEnv(size=7, render_mode="rgb_array")
    env.reset(seed=0)
    env.place((2, 3), 0, (1, 1), 3, (5, 5), carrying_key=True)
    img = env.render()
    assert img.shape == (7 * 32, 7 * 32, 3) and img.dtype == np.uint8
    forward(env)  # opens the door
    assert not np.array_equal(img, env.render())


def test_pickle_round_trip():
    import pickle

    env = make("griddoorkey15")
    env.reset(seed=1)
    env.step(FORWARD)
    twin = pickle.loads(pickle.dumps(env))
    for a in (FORWARD, LEFT, FORWARD):
        np.testing.assert_array_equal(twin.step(a)[0]["observation"], env.step(a)[0]["observation"])


def test_registered_with_gymnasium():
    import gymnasium as gym

    env = gym.make("a2/GridDoorKey-15x15-v0")
    obs, info = env.reset(seed=0)
    assert obs["observation"].shape == (9,)
    env.step(0)
    assert env.unwrapped.max_episode_steps == 40
