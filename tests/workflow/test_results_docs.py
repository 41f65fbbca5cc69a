"""docs/results.md quotes the committed results exactly: the claims reports
(results/paper/claims.md, and results/early/claims.md in its section on the robot tasks' first
epochs) and, in its per-seed robot tables, the committed runs."""

import csv
import json
import re

from workflow_helpers import REPO

from a2.experiments import spec
from a2.runs.layout import seed_dirname


def _rows(md: str) -> dict[str, list[str]]:
    """Table rows of a claims.md, by their first cell (a check key or a claim id)."""
    out = {}
    for line in md.splitlines():
        if line.startswith("| ") and not line.startswith("|:"):
            cells = _cells(line)
            out.setdefault(cells[0], cells)
    return out


def _cells(line: str) -> list[str]:
    """The stripped cells of one markdown table row."""
    return [c.strip() for c in line.strip().strip("|").split("|")]


NUMBER = re.compile(r"(?<![\w.])[+-]?\d+\.\d+")


def readme_items(section: str) -> list[str]:
    """The section's bullets (with their continuation lines) and paragraphs, one string each."""
    items: list[list[str]] = []
    for line in section.splitlines():
        if not line.strip():
            items.append([])
        elif line.startswith("- ") or not items or not items[-1]:
            items.append([line])
        elif line.startswith("  ") or not items[-1][0].startswith("- "):
            items[-1].append(line)
        else:
            items.append([line])
    return [" ".join(x) for x in items if x]


EARLY_SECTION = "### Robot tasks: the first epochs at paper settings"
"""The section of docs/results.md that quotes the early scale's report."""


def quoting_items() -> list[tuple[str, str]]:
    """(scale, item) of every bullet or paragraph of docs/results.md's "Results so far": the
    robot section's quote the early report, the others the paper's."""
    section = (REPO / "docs" / "results.md").read_text().split("## Results so far", 1)[1].split("\n## ", 1)[0]
    paper, early = section.split(EARLY_SECTION, 1)
    early, rest = early.split("\n### ", 1) if "\n### " in early else (early, "")
    return [(s, item) for s, part in (("paper", paper + rest), ("early", early)) for item in readme_items(part)]


def test_readme_numbers_equal_the_committed_claims_report():
    """Every docs/results.md bullet or paragraph that names a check (`C1.fig4a`) or a claim
    (`C1`) quotes that row of its scale's claims.md: each decimal number in it is one of the
    row's, and the row's verdict is in it."""
    reports = {s: _rows((REPO / f"results/{s}/claims.md").read_text()) for s in ("paper", "early")}
    quoted = {"paper": 0, "early": 0}
    for scale, item in quoting_items():
        rows = reports[scale]
        keys = re.findall(r"`((?:C\d+|F\d+)(?:\.[\w.]+)?)`", item)
        if not keys:
            continue
        assert len(set(keys)) == 1, f"one check per README item: {item}"
        row = rows[keys[0]]
        numbers = set(NUMBER.findall(" ".join(row))) | {n.lstrip("+") for n in NUMBER.findall(" ".join(row))}
        for n in NUMBER.findall(item):
            assert n in numbers, f"{n} in the README's {keys[0]} item is not in claims.md: {row}"
        header = rows["claim"] if len(row) == len(rows["claim"]) else rows["check"]  # summary or check row
        verdict = row[header.index("verdict")]
        assert verdict in item, (keys[0], verdict)
        quoted[scale] += 1
    assert quoted["paper"] >= 20 and quoted["early"] >= 2, quoted


ROBOT_TABLE = "| seed | variant | test success by epoch | guided: door open | guided: block in chest | s for 3 epochs |"
"""Header of docs/results.md's per-seed tables of an early ChestPush panel."""

def robot_tables() -> list[tuple[str, list[list[str]]]]:
    """(runs folder, rows) of every per-seed robot table: the folder is the last
    `results/.../runs/<task>-<agent>/` path named in the text above the table, under its heading."""
    text = (REPO / "docs" / "results.md").read_text()
    out = []
    for before, after in zip(text.split(ROBOT_TABLE)[:-1], text.split(ROBOT_TABLE)[1:]):
        folders = re.findall(r"`(results/[\w/.-]*runs/[\w-]+)/`", before.rsplit("\n#### ", 1)[-1])
        rows = []
        for line in after.splitlines()[2:]:
            if not line.startswith("| "):
                break
            rows.append(_cells(line))
        out.append((folders[-1], rows))
    return out


def test_per_seed_robot_tables_equal_the_committed_runs():
    """Each row of a per-seed robot table (release test success, guided door and chest rates by
    epoch, wall seconds) is what that run's committed progress.csv and run.json hold."""
    # a table's variant column holds the legend names of Fig. 4d (= 4g): vanilla, AD, ADAE
    folder_of = {v.name: v.key for v in spec.load(REPO / "config" / "figures.yaml").panel("fig4d").variants}
    tables = robot_tables()
    assert len(tables) >= 2, "the Fig. 4d table and the Fig. 4g one"
    for folder, rows in tables:
        assert rows, folder
        for seed, variant, success, door, chest, wall in rows:
            run = REPO / folder / folder_of[variant] / seed_dirname(int(seed))
            progress = list(csv.DictReader((run / "progress.csv").open()))
            by_epoch = lambda col: " / ".join(f"{float(r[col]):.2f}" for r in progress)  # noqa: E731
            assert success == by_epoch("release_test_success"), run
            assert door == by_epoch("release_demo_success_0"), run
            assert chest == by_epoch("release_demo_success_2"), run
            seconds = json.loads((run / "run.json").read_text())["finished"]["wall_s"]
            assert wall == f"{seconds:,.0f}", run
