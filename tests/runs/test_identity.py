"""a2.runs.identity: what defines a run, and the one staleness rule that a2 train, a2 status
and the workflow share."""

from a2.runs.identity import LEGACY_SUBSTEPS, identity, stale_fields


def info_of(task, agent, eta, tau, **identity_changes):
    """A finished run's run.json as today's code would write it, with ``identity_changes``."""
    ident = {**identity(task, agent, "early", 11, eta, tau), **identity_changes}
    ident = {k: v for k, v in ident.items() if v is not None}
    return {"task": task, "agent": agent, "scale": "early", "eta": eta, "tau": tau, "seed": 11, "identity": ident,
            "loop": ident["loop"]}


def test_a_run_of_todays_settings_is_not_stale():
    for args in (("chestpush", "ddpg", 0.75, 0.3), ("chestpush", "sac", 0.0, None), ("griddoorkey25", "dqn", 0.75, 0.3)):
        assert stale_fields(info_of(*args)) == [], args


def test_a_robot_run_of_the_legacy_control_period_is_stale():
    old = info_of("chestpush", "ddpg", 0.75, None, task_options=None)  # 0.04 s: named nowhere
    assert "task_options" not in old["identity"] and stale_fields(old) == ["task_options"]
    assert identity("chestpush", "ddpg", "early", 11, 0.75, None, substeps=LEGACY_SUBSTEPS).get("task_options") is None


def test_an_adaptive_exploration_run_fed_by_another_rule_is_stale_and_one_without_ae_is_not():
    adae = info_of("chestpush", "ddpg", 0.75, 0.3, success_rule=None)  # AE fed by ours
    assert stale_fields(adae) == ["success_rule"]
    ad = info_of("chestpush", "ddpg", 0.75, None)
    assert "success_rule" not in ad["identity"] and stale_fields(ad) == []


def test_other_budgets_are_named_by_their_loop_field():
    info = info_of("griddoorkey25", "dqn", 0.75, 0.3)
    info["identity"]["loop"] = info["loop"] = {**info["loop"], "epochs": 99}
    assert stale_fields(info) == ["epochs"]


def test_a_run_json_with_too_little_to_judge_is_not_called_stale():
    assert stale_fields({}) == [] and stale_fields({"task": "chestpush", "scale": "early", "eta": 0.0}) == []


def test_a_robot_run_json_without_an_identity_cannot_be_judged_and_says_so():
    info = info_of("chestpush", "ddpg", 0.75, None)
    del info["identity"]
    assert stale_fields(info) == ["identity"]
    grid = info_of("griddoorkey25", "dqn", 0.75, 0.3)
    del grid["identity"]
    assert stale_fields(grid) == []  # judged by its loop, as before identities were recorded


def test_another_agent_config_is_named():
    info = info_of("chestpush", "ddpg", 0.0, None)
    info["identity"]["agent_config"] = {**info["identity"]["agent_config"], "lr": 0.5}
    assert stale_fields(info) == ["agent_config"]
