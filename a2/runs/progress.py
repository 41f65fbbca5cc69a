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
