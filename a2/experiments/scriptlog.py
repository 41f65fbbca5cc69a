"""Every workflow script opens its rule's log first (the Snakemake workflow template's rule)."""

from __future__ import annotations

import sys
from typing import Any, TextIO


def open_log(smk: Any) -> TextIO:
    """Open ``smk.log[0]`` (line-buffered) and send stderr there too, so warnings and the
    traceback of a failing script land in the rule's log, not only on the console."""
    log = open(smk.log[0], "w", buffering=1)
    sys.stderr = log
    return log
