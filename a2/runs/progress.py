"""progress.csv: one row per epoch, as text.

The columns are documented in ``a2.cli.train`` (the command that writes them); every column but
those in ``WALL_COLUMNS`` is reproducible bit for bit, solo or in any batch.
"""

from __future__ import annotations

import csv
import io
import math
from typing import Any

WALL_COLUMNS = ("wall_s",)
"""Columns of progress.csv that depend on the wall clock: a run's rows are reproducible
(solo or in any batch) in every other column; run.json lists them under ``wall_columns``."""

SUCCESS_COLUMNS = {"last_step": ("test_success", "demo_success_"),
                   "release": ("release_test_success", "release_demo_success_")}
"""Per test-success rule (docs/method.md section 9): the final-goal column and the prefix of
the guided columns that a figure draws for a run of a task that follows that rule."""

RULE_WORDS = {"last_step": "last-step rule", "release": "release rule"}
"""How printed lines name a rule, so that a number is never read as the other rule's."""


def task_test_column(task: str) -> tuple[str, str]:
    """The final-goal test column of progress.csv by ``task``'s own rule (the one its figures
    draw) and that rule's name; a task not registered in this process counts as ours."""
    from a2.envs import task_spec

    try:
        rule = task_spec(task).success_rule
    except ValueError:
        rule = "last_step"
    return SUCCESS_COLUMNS[rule][0], rule


def fmt(v: Any) -> str:
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    return str(v)


def rows_to_csv(rows: list[dict[str, Any]]) -> str:
    """The rows as CSV; its columns: every row's, in order of first appearance (a run resumed
    from a checkpoint written by older code has early rows without the newer columns, which
    stay empty there)."""
    buf = io.StringIO()
    if rows:
        w = csv.writer(buf, lineterminator="\n")
        cols = list(dict.fromkeys(c for r in rows for c in r))
        w.writerow(cols)
        for r in rows:
            w.writerow([fmt(r.get(c, float("nan"))) for c in cols])
    return buf.getvalue()


def read_rows(path) -> list[dict[str, str]]:
    """progress.csv (or progress.partial.csv) as written: one dict of column -> text per row."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def first_difference(committed: list[dict[str, str]], retrained: list[dict[str, str]],
                     epochs: int) -> str | None:
    """Where the first ``epochs`` rows of two progress files differ, in any column but
    ``WALL_COLUMNS``: ``"epoch E, column C: committed X, retrained Y"`` for the first one (by
    epoch, then column order), None when they agree. Values are compared as the text written,
    which is exact: floats are written as ``repr``, which reads back to the same bits."""
    for e in range(epochs):
        if e >= len(committed) or e >= len(retrained):
            which = "committed" if e >= len(committed) else "retrained"
            return f"epoch {e + 1}: the {which} run has only {min(len(committed), len(retrained))} rows"
        a, b = committed[e], retrained[e]
        for col in dict.fromkeys([*a, *b]):
            if col in WALL_COLUMNS:
                continue
            if a.get(col) != b.get(col):
                return (f"epoch {e + 1}, column {col}: committed {a.get(col, '(no such column)')!s}, "
                        f"retrained {b.get(col, '(no such column)')!s}")
    return None
