"""Resampling seeds with replacement, and the random stream each statistic draws from.

Plots (``band: bootstrap95``) draw their per-epoch bands here; the aggregate view
(``aggregate_view``) its stratified bootstrap. The claims' checks need no resampling: their
intervals are t intervals and their tests enumerate every arrangement (``smallsample``).
Every bootstrapped statistic draws from its own stream, seeded with ``bootstrap_seed``
and the statistic's name and scope (``stream``), so that adding runs to one panel cannot
move the interval of a statistic that does not read them.
"""

from __future__ import annotations

import hashlib

import numpy as np


def seed_resamples(n_seeds: int, n_boot: int, rng: np.random.Generator) -> np.ndarray:
    """``(n_boot, n_seeds)`` indices: each row one resample of the seeds, with replacement."""
    return rng.integers(0, n_seeds, size=(n_boot, n_seeds))


def percentile_ci(samples: np.ndarray, axis: int = -1) -> tuple[np.ndarray, np.ndarray]:
    """The 2.5 % and 97.5 % percentiles of bootstrap samples along ``axis``."""
    lo, hi = np.percentile(samples, [2.5, 97.5], axis=axis)
    return lo, hi


def stream(base_seed: int, *names: str) -> np.random.Generator:
    """A generator of its own for the statistic ``names`` (e.g. "poi", "auc", "AD>vanilla",
    "fig4a"): the same names give the same draws whatever else the report computes."""
    digest = hashlib.sha256("\x1f".join(names).encode()).digest()
    words = np.frombuffer(digest[:16], dtype=np.uint32).tolist()
    return np.random.default_rng([int(base_seed), *words])
