"""a2.experiments.spec and spec_checks: the run grid derived from config/figures.yaml, and the
declaration checked as a whole, each problem named by file, line or key."""

import pytest

from a2.experiments.spec import load
from a2.experiments.spec_checks import agents_for


def test_grid_is_derived_from_the_declaration(spec):
    seeds = [11, 22, 33, 44, 55]
    fig3 = spec.runs(seeds, spec.panels_of("fig3"))
    fig4 = spec.runs(seeds, spec.panels_of("fig4"))
    both = spec.runs(seeds)
    assert len(spec.panels_of("fig3")) == 6 and len(spec.panels_of("fig4")) == 9
    assert len(fig3) == 3 * (5 + 6) * 5       # eta and tau ablations on three pairs
    assert len(fig4) == 9 * 3 * 5             # vanilla / AD / ADAE on nine panels
    # Fig. 4's vanilla, AD and ADAE runs on the ablation pairs are the same runs as Fig. 3's
    assert len(set(fig3) & set(fig4)) == 3 * 3 * 5
    assert len(both) == 255
    assert all(r in both for p in spec.panels for r in spec.panel_runs(p, seeds))


def test_the_aggregate_view_normalises_by_the_tasks_of_fig4_panels_with_runs_only(spec):
    # fig3a trains GridDoorKey25 too, but the aggregate view pools Fig. 4 panels only
    assert spec.aggregate_tasks({"fig3a", "fig4a"}.__contains__) == ["griddoorkey15"]
    assert spec.aggregate_tasks({"fig4b", "fig4a", "fig4d"}.__contains__) == ["chestpush", "griddoorkey15", "griddoorkey25"]
    assert spec.aggregate_tasks(lambda panel_id: False) == []


def test_variant_colours_are_one_per_variant(spec):
    colours = [v.color for v in spec.variants.values()]
    assert len(set(colours)) == len(colours)
    names = {v.name for p in spec.panels_of("fig4") for v in p.variants}
    assert names == {"vanilla", "AD", "ADAE"}


def test_agents_fit_tasks_by_their_action_kind():
    assert agents_for("griddoorkey25") == ["dqn"] and agents_for("blockstack") == ["ddpg", "sac"]


VANILLA = 'vanilla:    {eta: 0.0,  tau: null, name: vanilla, label: "vanilla (η = 0)",   color: "#1f77b4"}'
FIG4A = "a: {task: griddoorkey15,     agent: dqn,  study: general, variants: [vanilla, ad, adae]}"


@pytest.mark.parametrize("old,new,msg", [
    (VANILLA, VANILLA + "\n  " + VANILLA, "line 17: key 'vanilla' appears twice in one mapping (first on line 16)"),
    ("eta: 0.0,  tau: null, name: vanilla", "eta: 1.5,  tau: null, name: vanilla",
     "variants.vanilla.eta: 1.5 is not allowed; allowed: share of demonstrated episodes: a number in [0, 1]"),
    ("eta: 0.0,  tau: null, name: vanilla", "eta: 0.0,  tau: 0, name: vanilla",
     "variants.vanilla.tau: 0 is not allowed; allowed: adaptive-exploration rate tau_S: a number in (0, 1], or null"),
    ("eta: 0.0,  tau: null, name: vanilla", "eta: 0.0,  tau: 1.5, name: vanilla", "variants.vanilla.tau: 1.5"),
    ('"vanilla (η = 0)",   color: "#1f77b4"', '"vanilla (η = 0)"',
     "variants.vanilla: the field 'color' is missing; give a matplotlib colour"),
    (FIG4A, FIG4A.replace("griddoorkey15,    ", "chestpush,"),
     "figures.fig4.panels.a.agent: dqn cannot train chestpush (a robot task); allowed: ddpg or sac"),
    ("b: {task: chestpush,     agent: ddpg", "b: {task: griddoorkey15, agent: ddpg",
     "figures.fig3.panels.b.agent: ddpg cannot train griddoorkey15 (a grid task); allowed: dqn"),
    ("chestpush: {title: ChestPush}", "chestpush: {title: ChestPush, kind: robot}",
     "tasks.chestpush: unknown field(s) 'kind'; allowed: title"),  # a task's kind is the registry's
    ("chestpush: {title: ChestPush}", "chestpush: {title: ChestPush}\n  chestpull: {title: ChestPull}",
     "tasks.chestpull: not a registered task; allowed: griddoorkey15"),
    (FIG4A, FIG4A.replace("agent: dqn, ", "agent: dqm, "),
     "figures.fig4.panels.a.agent: unknown agent 'dqm'; allowed: dqn, ddpg, sac"),
    ("variants: [vanilla, ad, adae]}", "variants: [vanilla, ad, adea]}", "unknown variant(s) ['adea']"),
    ("study: subgoals, subgoal: 3,", "study: subgoals, subgoal: 4,",
     "figures.stalls.panels.c.subgoal: chestpush has 3 subgoals (door open, behind block, block in chest); "
     "allowed: 1 to 3"),
    (FIG4A, FIG4A.replace("study: general,", "study: general, subgoal: 1,"),
     "figures.fig4.panels.a.subgoal: only a subgoals panel draws one subgoal; remove it or set study: subgoals"),
    ("study: subgoals, subgoal: 3,", "study: subgoals, subgoal: 0,", "figures.stalls.panels.c.subgoal: 0"),
    ("bands: [ad, adae, adae_tau0.1]", "bands: [ad, adae, vanilla_x]",
     "figures.fig3.bands: ['vanilla_x'] are not variants of its panels"),
    ("bands: [ad, adae, adae_tau0.1]", "bands: []", "figures.fig3.bands: [] is not allowed"),
])
def test_figure_declaration_is_checked_as_a_whole(tree, old, new, msg):
    path = tree / "config" / "figures.yaml"
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(ValueError) as err:
        load(path)
    assert str(path) in str(err.value) and msg in str(err.value), str(err.value)


def test_a_figure_mixing_subgoals_and_curves_is_refused(tree):
    path = tree / "config" / "figures.yaml"
    text = path.read_text().replace("a: {task: chestpush,         agent: ddpg, study: subgoals",
                                    "a: {task: chestpush,         agent: ddpg, study: general")
    path.write_text(text)
    with pytest.raises(ValueError, match="mixes subgoals panels with success-curve panels"):
        load(path)


def test_two_variants_of_one_setting_are_refused(tree):
    path = tree / "config" / "figures.yaml"
    text = path.read_text().replace("ad_eta0.25: {eta: 0.25,", "ad_eta0.25: {eta: 0.75,")
    path.write_text(text)
    with pytest.raises(ValueError, match=r"two variants declare the same \(eta, tau\) setting: \['eta0.75-taunone'\]"):
        load(path)


def test_one_subgoal_of_a_task_that_names_none_is_refused(tree, monkeypatch):
    from dataclasses import replace

    from a2.envs import TASKS

    monkeypatch.setitem(TASKS, "pointreach", replace(TASKS["pointreach"], subgoals=()))
    path = tree / "config" / "figures.yaml"
    text = path.read_text().replace("  blockstack: {title: BlockStack}\n",
                                    "  blockstack: {title: BlockStack}\n  pointreach: {title: PointReach}\n")
    text = text.replace("a: {task: chestpush, agent: ddpg, study: subgoals, subgoal: 1,",
                        "a: {task: pointreach, agent: ddpg, study: subgoals, subgoal: 1,")
    path.write_text(text)
    with pytest.raises(ValueError, match="figures.stalls.panels.a.subgoal: pointreach names no subgoals"):
        load(path)
