"""The committed runs can be re-derived: one grid paper run is re-trained on every CI run, and
every run trained under the pinned numerics says so in its run.json."""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from gymnasium.spaces import Box, Discrete

from a2 import numerics
from a2.agents import agent_class, make_agent
from a2.config import agent_config
from a2.runs.progress import read_rows

ROOT = Path(__file__).resolve().parents[1]
VERIFIED_RUN = ROOT / "results/paper/runs/griddoorkey15-dqn/eta0.75-tau0.3/seed11"
"""The run CI re-trains: GridDoorKey15 ADAE, seed 11, at paper scale (about 1-2 minutes for
its first epoch). A change to what the code computes makes its first row differ."""

INCOMING_RUNS = sorted((ROOT / "results" / "incoming").glob("*/runs/*/*/seed*/run.json"))
PANEL_RUNS = sorted((ROOT / "results").glob("*/runs/*/*/seed*/run.json"))
"""The runs the figures draw, ``results/<scale>/runs/<task>-<agent>/...`` (superseded and
incoming ones live one level deeper)."""


def _pinned(info_file: Path) -> bool:
    return numerics.run_is_pinned(json.loads(info_file.read_text()))


PINNED_RUNS = INCOMING_RUNS + [f for f in PANEL_RUNS if _pinned(f)]


@pytest.mark.slow
def test_a_committed_grid_paper_run_reproduces_its_first_epoch():
    got = subprocess.run([sys.executable, "-m", "a2", "verify", str(VERIFIED_RUN)], capture_output=True, text=True)
    assert got.returncode == 0, got.stderr
    assert got.stdout == "reproduced\n"


def test_the_verified_run_is_a_finished_pinned_paper_run():
    info = json.loads((VERIFIED_RUN / "run.json").read_text())
    assert (VERIFIED_RUN / "progress.csv").is_file()
    assert info["scale"] == "paper" and info["task"].startswith("griddoorkey")
    assert info["numerics"]["settings"][numerics.MODE_VAR] == "pinned"


@pytest.mark.parametrize("path", PINNED_RUNS, ids=lambda p: str(p.parent.relative_to(ROOT)))
def test_every_incoming_or_pinned_run_records_the_pinned_numerics_and_its_cpu(path):
    info = json.loads(path.read_text())
    assert info["numerics"]["settings"] == {numerics.MODE_VAR: "pinned", **numerics.PINNED}
    assert info["numerics"]["in_effect"]["mkl_cbwr_branch"] == 3
    assert info["cpu"]["model"] != "unknown" and info["cpu"]["flags"]
    assert not info["git_dirty"], "a committed result must come from committed code"


def test_each_drawn_task_and_agent_holds_runs_of_one_kind_only():
    """A figure never mixes runs from before the pinning with runs under it: a task x agent's
    retrained runs wait in results/incoming/ until every run it draws has been retrained
    (results/incoming/README.md); the two kinds are told apart by ``a2.numerics.run_is_pinned``."""
    kinds: dict[Path, set[bool]] = {}
    for info_file in PANEL_RUNS:
        kinds.setdefault(info_file.parents[2], set()).add(_pinned(info_file))
    assert kinds and {str(k.relative_to(ROOT)): v for k, v in kinds.items() if len(v) > 1} == {}


SUPERSEDED_UNPINNED = sorted((ROOT / "results/superseded").glob("*-unpinned/runs/*/*/seed*/run.json"))
"""Old runs of a retrained panel, ``results/superseded/<scale>-unpinned/runs/...``."""


def test_the_superseded_runs_are_the_unpinned_ones_their_panels_replaced():
    """results/superseded/<scale>-unpinned/ holds a retrained panel's old runs: every one from
    before the pinning, and each task x agent there is drawn now from pinned runs only, from
    results/<scale>/runs/."""
    assert any("paper-unpinned" in str(f) for f in SUPERSEDED_UNPINNED)
    assert not any(_pinned(f) for f in SUPERSEDED_UNPINNED)
    for old in SUPERSEDED_UNPINNED:
        scale = old.parents[4].name.removesuffix("-unpinned")
        new = ROOT / "results" / scale / "runs" / old.relative_to(old.parents[3])
        assert new.is_file() and _pinned(new), f"{old.parent} was superseded, but {new} is not a pinned run"


def ae_is_neutral_at_zero(agent: str) -> bool:
    """Whether the agent's AE rule at S = 0 gives its exploration without AE (Eqs. 2 and 3 do,
    Eq. 1 against DQN's decaying epsilon does not), asked of the agent's own rule."""
    space = Discrete(3) if agent_class(agent).discrete else Box(-1.0, 1.0, (2,), np.float32)
    probe = make_agent(agent, 2, 2, space, agent_config(agent))
    for steps in (0, 10_000, 1_000_000):
        with_ae, without = probe.exploration(np.zeros(3), steps, 3), probe.exploration(None, steps, 3)
        if with_ae.keys() != without.keys() or any(not np.array_equal(with_ae[k], without[k]) for k in with_ae):
            return False
    return True


def ad_adae_pairs() -> list[tuple[Path, Path]]:
    """Committed (AD, ADAE) folders of one task, agent, scale, eta and seed whose agent explores
    alike at S = 0: until the first test moves ADAE's S, the two runs are one computation."""
    pairs = []
    for info_file in PINNED_RUNS:
        ad = json.loads(info_file.read_text())
        if ad["tau"] is not None or not ad["eta"] or not ae_is_neutral_at_zero(ad["agent"]):
            continue
        for other in info_file.parent.parent.parent.glob(f"*/seed{ad['seed']}/run.json"):
            adae = json.loads(other.read_text())
            if adae["tau"] is not None and adae["eta"] == ad["eta"] and adae["scale"] == ad["scale"]:
                pairs.append((info_file.parent, other.parent))
    return pairs


def test_only_the_robot_agents_explore_alike_with_and_without_ae_at_zero():
    assert [a for a in ("dqn", "ddpg", "sac") if ae_is_neutral_at_zero(a)] == ["ddpg", "sac"]


AE_COLUMNS = re.compile(r"(ae_rate|eps|sigma|std_scale)_\d+")
"""What ADAE's row reports after its S moved (S and the exploration it now selects)."""


def test_the_committed_robot_runs_hold_an_ad_adae_pair_to_compare():
    """The last test is not vacuous: ChestPush DDPG has pairs, one of them (seed 33) with
    more than one epoch explored as AD."""
    pairs = [(ad, adae) for ad, adae in ad_adae_pairs() if "chestpush-ddpg" in str(ad)]
    assert pairs and any(epochs_explored_as_ad(read_rows(adae / "progress.csv")) > 1 for _, adae in pairs)


def epochs_explored_as_ad(adae_rows: list[dict]) -> int:
    """How many leading epochs of an ADAE run explored exactly as its AD run did: epoch 1
    (S starts at 0), and each next epoch while every S_i the last one ended with
    (``ae_rate_i``, Eq. 4) is still 0."""
    n = 1
    for row in adae_rows[:-1]:
        if any(float(v) != 0 for k, v in row.items() if k.startswith("ae_rate_")):
            break
        n += 1
    return n


def test_an_adae_run_explores_as_ad_until_one_of_its_rates_leaves_zero():
    rows = [{"ae_rate_0": "0.0", "ae_rate_1": "0.0"}, {"ae_rate_0": "0.0", "ae_rate_1": "0.2"}, {"ae_rate_0": "0.1"}]
    assert epochs_explored_as_ad(rows) == 2
    assert epochs_explored_as_ad(rows[:1]) == 1 and epochs_explored_as_ad([{"ae_rate_0": "0.3"}] + rows) == 1


@pytest.mark.parametrize("ad,adae", ad_adae_pairs(), ids=lambda p: str(p.relative_to(ROOT)))
def test_committed_ad_and_adae_of_a_seed_agree_while_adae_explores_as_ad(ad, adae):
    """S = 0 throughout epoch 1, and in every later epoch that began with S still 0, so every
    learning and test column of those rows is equal (ChestPush DDPG seed 33: all three); a
    difference would mean the two runs were parted by something outside the method (code,
    CPU kernels), which is what the pinned numerics rule out."""
    rows_ad, rows_adae = read_rows(ad / "progress.csv"), read_rows(adae / "progress.csv")
    n = epochs_explored_as_ad(rows_adae)
    same = [k for k in rows_ad[0] if k != "wall_s" and not AE_COLUMNS.fullmatch(k)]
    assert [{k: r[k] for k in same} for r in rows_ad[:n]] == [{k: r[k] for k in same} for r in rows_adae[:n]]
