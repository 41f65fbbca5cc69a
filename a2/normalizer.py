"""Running z-score normaliser of observations and goals (DDPG and SAC).

Statistics are sums in float64 over every vector seen so far; ``update`` is called after
each training episode with its states / achieved goals. ``normalize`` returns
``clip((x - mean) / (std + eps), -clip, clip)`` in float32. Before any data mean = 0, std = 1.
"""

from __future__ import annotations

import numpy as np


class RunningNormalizer:
    def __init__(self, dim: int, eps: float = 1e-3, clip: float = 5.0) -> None:
        self.dim = int(dim)
        self.eps = float(eps)
        self.clip = float(clip)
        self.count = 0
        self.sum = np.zeros(self.dim, np.float64)
        self.sumsq = np.zeros(self.dim, np.float64)
        self._refresh()

    def _refresh(self) -> None:
        if self.count == 0:
            self.mean = np.zeros(self.dim, np.float32)
            self.std = np.ones(self.dim, np.float32)
        else:
            mean = self.sum / self.count
            var = np.maximum(self.sumsq / self.count - mean**2, 0.0)
            self.mean = mean.astype(np.float32)
            self.std = np.sqrt(var).astype(np.float32)
        self._inv = (1.0 / (self.std + self.eps)).astype(np.float32)

    def update(self, x: np.ndarray) -> None:
        x = np.asarray(x, np.float64).reshape(-1, self.dim)
        self.count += len(x)
        self.sum += x.sum(axis=0)
        self.sumsq += (x * x).sum(axis=0)
        self._refresh()

    def normalize(self, x: np.ndarray) -> np.ndarray:
        z = (np.asarray(x, np.float32) - self.mean) * self._inv
        return np.clip(z, -self.clip, self.clip, out=z)

    def state_dict(self) -> dict:
        return {"count": self.count, "sum": self.sum.copy(), "sumsq": self.sumsq.copy()}

    def load_state_dict(self, state: dict) -> None:
        self.count = int(state["count"])
        self.sum = np.asarray(state["sum"], np.float64).copy()
        self.sumsq = np.asarray(state["sumsq"], np.float64).copy()
        self._refresh()


class IdentityNormalizer:
    """DQN uses no normalisation: same interface, does nothing."""

    def __init__(self, dim: int) -> None:
        self.dim = int(dim)

    def update(self, x: np.ndarray) -> None:
        pass

    def normalize(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(x, np.float32)

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None:
        pass
