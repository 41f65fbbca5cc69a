"""Networks of R runs stacked into one module, and their numpy twin for acting.

Every network holds the weights of ``R`` independent runs (``R = 1`` for a solo run):
layer ``k`` is a weight ``(R, out, in)`` and a bias ``(R, out)``, and a forward maps
``(R, B, in)`` to ``(R, B, out)`` with one ``torch.baddbmm`` per layer. Run ``r``'s slice
of a batched forward/backward is bit-identical to the same computation on that run
alone (per-slice gemm; elementwise optimisers), so a batch of runs is R solo runs done
in one sequence of kernels (PureJaxRL's idea, in torch). The losses of the runs are
summed before ``backward``: run ``r``'s gradient is then exactly the gradient of its
own loss.

Exactness needs one more rule: torch's elementwise CPU kernels (Adam, polyak lerp,
exp, ...) run vectorised chunks plus a scalar tail, and the two may round differently
(FMA). So every per-run block of a stacked parameter is a multiple of ``PAD`` floats:
weights are ``out x in`` with ``in`` or ``out`` a hidden width (64, 128, 256), and the
biases are stored padded to ``PAD`` columns (the padding never receives a gradient and
stays 0). Every slice then lies in the vectorised part for any R, R = 1 included.
This holds for one thread and for batch sizes that are multiples of ``PAD``.

Initialisation: orthogonal weights, zero biases, drawn from the *run's own* generator
(``init_generators``, seeded with the run's seed), so a run's initial weights never
depend on which other runs share its batch.

``NumpyStackedMLP`` holds numpy arrays that, on CPU, are views of the torch parameters
(``tensor.numpy()`` shares memory and every optimiser / polyak / ``load_state_dict``
update is in place), so acting never goes stale; on another device ``refresh()``
copies the weights back (the loop calls it after the updates of an episode).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch
from torch import nn


PAD = 64
"""Per-run blocks of stacked tensors are multiples of this many floats (see above)."""


def padded(n: int) -> int:
    """``n`` rounded up to a multiple of ``PAD``."""
    return -(-int(n) // PAD) * PAD


def init_generators(seeds: Sequence[int]) -> list[torch.Generator]:
    """One CPU generator per run, seeded with the run's seed (network initialisation)."""
    return [torch.Generator().manual_seed(int(s)) for s in seeds]


class StackedMLP(nn.Module):
    """R MLPs ``in -> hidden... -> out`` (ReLU between layers, optional tanh output)."""

    def __init__(self, gens: Sequence[torch.Generator], in_dim: int, hidden: tuple[int, ...],
                 out_dim: int, out_tanh: bool = False) -> None:
        super().__init__()
        R = len(gens)
        dims = [int(in_dim), *map(int, hidden), int(out_dim)]
        self.n_runs, self.out_tanh, self.dims = R, out_tanh, dims
        self.weights = nn.ParameterList(nn.Parameter(torch.empty(R, b, a)) for a, b in zip(dims[:-1], dims[1:]))
        self.biases = nn.ParameterList(nn.Parameter(torch.zeros(R, padded(b))) for b in dims[1:])
        with torch.no_grad():
            for w in self.weights:
                for r, g in enumerate(gens):
                    nn.init.orthogonal_(w[r], generator=g)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            if w.shape[1] == 1:  # a width-1 head: torch's bmm takes a gemv path whose slices are
                # not exact across R, the explicit product-and-sum is
                x = (x * w).sum(-1, keepdim=True) + b[:, None, :1]
            else:  # slice the padding off only where there is some (the slice costs a backward op)
                bias = b if b.shape[1] == w.shape[1] else b[:, : w.shape[1]]
                x = torch.baddbmm(bias.unsqueeze(1), x, w.transpose(1, 2))
            if i < last:
                x = torch.relu(x)
        return torch.tanh(x) if self.out_tanh else x


class StackedTwinCritic(nn.Module):
    """Two independent stacked Q(s, g, a) networks; outputs ``(R, B)`` each."""

    def __init__(self, gens: Sequence[torch.Generator], in_dim: int, hidden: tuple[int, ...]) -> None:
        super().__init__()
        self.q1 = StackedMLP(gens, in_dim, hidden, 1)
        self.q2 = StackedMLP(gens, in_dim, hidden, 1)

    def forward(self, xa: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.q1(xa).squeeze(-1), self.q2(xa).squeeze(-1)


class StackedGaussianActor(nn.Module):
    """Stacked trunk -> (mean, log_std) per action dimension; log_std clamped."""

    def __init__(self, gens: Sequence[torch.Generator], in_dim: int, hidden: tuple[int, ...], act_dim: int,
                 log_std_min: float, log_std_max: float) -> None:
        super().__init__()
        self.net = StackedMLP(gens, in_dim, hidden, 2 * act_dim)
        self.act_dim = act_dim
        self.log_std_min, self.log_std_max = log_std_min, log_std_max

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        out = self.net(x)
        mean, log_std = out[..., : self.act_dim], out[..., self.act_dim:]
        return mean, log_std.clamp(self.log_std_min, self.log_std_max)

    def sample(self, x: torch.Tensor, gens: Sequence[torch.Generator]) -> tuple[torch.Tensor, torch.Tensor]:
        """Reparameterised tanh-Gaussian actions ``(R, B, A)`` and log-probabilities ``(R, B)``.

        Run ``r``'s noise comes from its own generator ``gens[r]``.
        """
        mean, log_std = self(x)
        std = log_std.exp()
        shape = mean.shape[1:]
        noise = torch.stack([torch.randn(shape, generator=g, device=mean.device, dtype=mean.dtype)
                             for g in gens])
        u = mean + std * noise
        a = torch.tanh(u)
        # log N(u; mean, std) - log|d tanh(u)/du|, the latter as 2 (log 2 - u - softplus(-2u))
        logp = (-0.5 * noise.pow(2) - log_std - 0.5 * np.log(2 * np.pi)).sum(-1)
        logp = logp - (2.0 * (np.log(2.0) - u - nn.functional.softplus(-2.0 * u))).sum(-1)
        return a, logp


class NumpyStackedMLP:
    """numpy twin of a ``StackedMLP``: one forward for one observation of each chosen run."""

    def __init__(self, mlp: StackedMLP) -> None:
        self.mlp = mlp
        self.out_tanh = mlp.out_tanh
        self.refresh()

    def refresh(self) -> None:
        self.layers = [(w.detach().cpu().numpy(), b.detach()[:, : w.shape[1]].cpu().numpy())
                       for w, b in zip(self.mlp.weights, self.mlp.biases)]

    def __call__(self, x: np.ndarray, runs: np.ndarray | None = None) -> np.ndarray:
        """``x`` is ``(n, in)``, row i for run ``runs[i]`` (default: all runs in order)."""
        last = len(self.layers) - 1
        h = np.asarray(x, np.float32)[:, :, None]
        for i, (w, b) in enumerate(self.layers):
            if runs is not None:
                w, b = w[runs], b[runs]
            h = w @ h + b[:, :, None]
            if i < last:
                np.maximum(h, 0.0, out=h)
        h = h[:, :, 0]
        return np.tanh(h) if self.out_tanh else h


def polyak_update(target: nn.Module, online: nn.Module, rate: float) -> None:
    """target <- (1 - rate) * target + rate * online, in place."""
    with torch.no_grad():
        torch._foreach_lerp_(list(target.parameters()), list(online.parameters()), rate)


def adam(params, lr: float) -> torch.optim.Adam:
    """Adam with torch's fused kernel (CPU and CUDA): elementwise, so stacking runs is exact."""
    return torch.optim.Adam(params, lr=lr, fused=True)
