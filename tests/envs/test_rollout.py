"""Rollout helpers (Policy, RandomPolicy, run_episode, success_share) and ``a2 ceiling``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from a2 import cli
from a2.envs import make, make_solver
from a2.envs.rollout import RandomPolicy, run_episode, success_share


def a2_main(monkeypatch, argv):
    """The real ``a2`` entry point (it imports only the chosen subcommand's module)."""
    return cli.main(argv)


def test_random_policy_is_seeded_and_leaves_env_space_alone():
    env = make("griddoorkey15")
    p, q = RandomPolicy(env, seed=3), RandomPolicy(env, seed=3)
    seq_p = [int(p.act(None)) for _ in range(50)]
    assert seq_p == [int(q.act(None)) for _ in range(50)]
    assert seq_p != [int(RandomPolicy(env, seed=4).act(None)) for _ in range(50)]
    assert set(seq_p) == {0, 1, 2}
    env.action_space.seed(0)
    before = [int(env.action_space.sample()) for _ in range(20)]
    env.action_space.seed(0)
    RandomPolicy(env, seed=123)
    assert [int(env.action_space.sample()) for _ in range(20)] == before


def test_run_episode_follows_subgoals_and_calls_hook():
    env = make("griddoorkey15", max_episode_steps=1000)
    solver = make_solver("griddoorkey15", env)
    calls = []
    ep = run_episode(env, solver, 5, follow_subgoals=True,
                     on_step=lambda t, obs, info: calls.append((t, env.goal_index)))
    assert ep.success and ep.steps == calls[-1][0]
    assert [t for t, _ in calls] == list(range(ep.steps + 1))
    key, door, goal = ep.subgoals_reached
    # the active goal moves on right after each subgoal is reached
    assert calls[0][1] == 0 and calls[key - 1][1] == 0 and calls[key][1] == 1
    assert calls[door - 1][1] == 1 and calls[door][1] == 2
    assert goal == ep.steps


def test_run_episode_without_following_stays_on_final_goal():
    env = make("griddoorkey15", max_episode_steps=1000)
    solver = make_solver("griddoorkey15", env)
    seen = set()
    ep = run_episode(env, solver, 5, on_step=lambda t, o, i: seen.add(env.goal_index))
    assert seen == {2} and ep.success


def test_success_needs_the_final_goal_at_the_last_step():
    env = make("griddoorkey15", max_episode_steps=5)  # too short for the solver
    solver = make_solver("griddoorkey15", env)
    ep = run_episode(env, solver, 0, follow_subgoals=True)
    assert not ep.success and ep.steps == 5 and ep.subgoals_reached[2] == -1


def test_success_share():
    env = make("griddoorkey15")
    solver = make_solver("griddoorkey15", env)
    wins = [run_episode(env, solver, s).success for s in range(10, 30)]
    assert success_share(env, solver, 20, seed=10) == sum(wins) / 20
    assert success_share(env, RandomPolicy(env, 0), 20) == 0.0
    with pytest.raises(ValueError, match="episodes"):
        success_share(env, solver, 0)


# ------------------------------------------------------------------ a2 ceiling
def test_ceiling_cli_writes_json(tmp_path, monkeypatch, capsys):
    out = tmp_path / "sub" / "ceiling.json"
    rc = a2_main(monkeypatch, ["ceiling", "--task", "griddoorkey15", "--episodes", "30",
                               "--seed", "4", "--out", str(out)])
    assert rc == 0
    data = json.loads(out.read_text())
    assert set(data) == {"task", "episodes", "seed", "solver_success", "random_success", "max_episode_steps"}
    assert data["task"] == "griddoorkey15" and data["episodes"] == 30 and data["seed"] == 4
    assert data["max_episode_steps"] == 40
    assert 0.8 <= data["solver_success"] <= 1.0
    assert 0.0 <= data["random_success"] < data["solver_success"]
    env = make("griddoorkey15")
    assert data["solver_success"] == success_share(env, make_solver("griddoorkey15", env), 30, seed=4)
    assert list(tmp_path.glob("sub/*.tmp")) == []  # the temporary file was renamed away
    assert "griddoorkey15" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--task", "nosuchtask"], "unknown task 'nosuchtask'"),
        (["--task", "griddoorkey15", "--episodes", "0"], "--episodes must be >= 1"),
    ],
)
def test_ceiling_cli_errors(tmp_path, monkeypatch, capsys, argv, message):
    out = tmp_path / "c.json"
    rc = a2_main(monkeypatch, ["ceiling", *argv, "--out", str(out)])
    assert rc == 2 and not out.exists()
    assert message in capsys.readouterr().err


def test_ceiling_unknown_task_lists_the_valid_names(tmp_path, monkeypatch, capsys):
    a2_main(monkeypatch, ["ceiling", "--task", "gridoorkey15", "--out", str(tmp_path / "c.json")])
    err = capsys.readouterr().err
    assert "choose one of" in err and "griddoorkey25" in err


def test_ceiling_values_are_seeded():
    from a2.envs.ceiling import ceiling

    a, b = ceiling("griddoorkey25", 10, 1), ceiling("griddoorkey25", 10, 1)
    assert a == b
    assert np.isclose(a["solver_success"] * 10, round(a["solver_success"] * 10))
