"""The one bootstrap of the workflow: resampling the seeds of a group with replacement.

Plots (``band: bootstrap95``), the statistics table and the claims report all draw their
resamples here, with ``bootstrap_samples`` resamples and a generator seeded with
``bootstrap_seed`` from config/config.yaml, so every 95 % CI of the project is the same
percentile bootstrap over seeds.
"""

from __future__ import annotations

import numpy as np


def seed_resamples(n_seeds: int, n_boot: int, rng: np.random.Generator) -> np.ndarray:
    """``(n_boot, n_seeds)`` indices: each row one resample of the seeds, with replacement."""
    return rng.integers(0, n_seeds, size=(n_boot, n_seeds))


def percentile_ci(samples: np.ndarray, axis: int = -1) -> tuple[np.ndarray, np.ndarray]:
    """The 2.5 % and 97.5 % percentiles of bootstrap samples along ``axis``."""
    lo, hi = np.percentile(samples, [2.5, 97.5], axis=axis)
    return lo, hi
