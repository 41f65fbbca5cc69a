"""docs/results.md quotes the committed claims reports exactly: results/paper/claims.md, and
results/early/claims.md in its section on the robot tasks' first epochs."""

import re

from workflow_helpers import REPO


def _rows(md: str) -> dict[str, list[str]]:
    """Table rows of a claims.md, by their first cell (a check key or a claim id)."""
    out = {}
    for line in md.splitlines():
        if line.startswith("| ") and not line.startswith("|:"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            out.setdefault(cells[0], cells)
    return out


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
