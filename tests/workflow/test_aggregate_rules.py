"""A run's figures follow the test-success rule its run.json names (docs/method.md section 9)."""

import json

import pytest

import aggregate


def run_folder(tmp_path, rule):
    d = tmp_path / (rule or "none")
    d.mkdir()
    (d / "progress.csv").write_text(
        "epoch,env_steps,test_success,demo_success_0,demo_success_1,release_test_success,"
        "release_demo_success_0,release_demo_success_1\n1,10,0.1,0.2,0.3,0.4,0.5,0.6\n")
    if rule is not None:
        (d / "run.json").write_text(json.dumps({"success_rule": rule}))
    return d / "progress.csv"


@pytest.mark.parametrize("rule, final, guided", [(None, 0.1, [0.2, 0.3]), ("last_step", 0.1, [0.2, 0.3]),
                                                 ("release", 0.4, [0.5, 0.6])])
def test_a_run_is_drawn_by_the_rule_its_run_json_names(tmp_path, rule, final, guided):
    path = run_folder(tmp_path, rule)
    chosen = aggregate.run_success_rule(path)
    assert chosen == (rule or "last_step")
    assert aggregate.read_progress(path, rule=chosen)["success"].tolist() == [final]
    assert aggregate.read_progress(path, subgoals=True, rule=chosen)["success"].tolist() == guided


def test_an_unknown_rule_is_refused(tmp_path):
    with pytest.raises(ValueError, match="unknown success_rule 'best'"):
        aggregate.run_success_rule(run_folder(tmp_path, "best"))
