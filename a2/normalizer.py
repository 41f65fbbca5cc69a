"""Running z-score normalisers of observations and goals, one set of statistics per run.

Statistics are float64 sums over every vector a run has seen; ``update(r, x)`` is called
after each of run ``r``'s training episodes with its states / achieved goals.
``normalize`` returns ``clip((x - mean_r) / (std_r + eps), -clip, clip)`` in float32
(elementwise, so a run's result does not depend on the other runs). Before any data
mean = 0 and std = 1. DQN uses none (``enabled=False``: values pass through as float32).
"""

from __future__ import annotations

import numpy as np


class StackedNormalizer:
    def __init__(self, n_runs: int, dim: int, eps: float = 1e-3, clip: float | None = 5.0,
                 enabled: bool = True) -> None:
        self.n_runs, self.dim = int(n_runs), int(dim)
        self.eps, self.clip, self.enabled = float(eps), clip, enabled
        self.count = np.zeros(self.n_runs, np.int64)
        self.sum = np.zeros((self.n_runs, self.dim), np.float64)
        self.sumsq = np.zeros((self.n_runs, self.dim), np.float64)
        self.mean = np.zeros((self.n_runs, self.dim), np.float32)
        self.std = np.ones((self.n_runs, self.dim), np.float32)
        self._inv = np.zeros((self.n_runs, self.dim), np.float32)
        for r in range(self.n_runs):
            self._refresh(r)

    def _refresh(self, r: int) -> None:
        if self.count[r] == 0:
            self.mean[r], self.std[r] = 0.0, 1.0
        else:
            mean = self.sum[r] / self.count[r]
            var = np.maximum(self.sumsq[r] / self.count[r] - mean**2, 0.0)
            self.mean[r] = mean.astype(np.float32)
            self.std[r] = np.sqrt(var).astype(np.float32)
        self._inv[r] = (1.0 / (self.std[r] + self.eps)).astype(np.float32)

    def update(self, r: int, x: np.ndarray) -> None:
        if not self.enabled:
            return
        x = np.asarray(x, np.float64).reshape(-1, self.dim)
        self.count[r] += len(x)
        self.sum[r] += x.sum(axis=0)
        self.sumsq[r] += (x * x).sum(axis=0)
        self._refresh(r)

    def normalize(self, x: np.ndarray, runs: np.ndarray | None = None) -> np.ndarray:
        """``runs=None``: ``x`` is ``(R, ..., dim)``; else ``x`` is ``(n, dim)``, row i of run ``runs[i]``."""
        x = np.asarray(x, np.float32)
        if not self.enabled:
            return x
        if runs is None:
            shape = (self.n_runs,) + (1,) * (x.ndim - 2) + (self.dim,)
            mean, inv = self.mean.reshape(shape), self._inv.reshape(shape)
        else:
            mean, inv = self.mean[runs], self._inv[runs]
        z = (x - mean) * inv
        return np.clip(z, -self.clip, self.clip, out=z)

    def run_state(self, r: int) -> dict:
        return {"count": int(self.count[r]), "sum": self.sum[r].copy(), "sumsq": self.sumsq[r].copy()}

    def load_run_state(self, r: int, state: dict) -> None:
        self.count[r] = int(state.get("count", 0))
        if self.enabled:
            self.sum[r] = np.asarray(state["sum"], np.float64)
            self.sumsq[r] = np.asarray(state["sumsq"], np.float64)
        self._refresh(r)
