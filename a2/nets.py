"""Networks (orthogonal weights, zero biases) and their fast numpy forward for acting.

Acting on one observation through torch costs ~50 us per call; the same forward in
numpy is a few matrix-vector products (~10 us). ``NumpyMLP`` holds numpy arrays that,
on CPU, are *views* of the torch parameters (``tensor.numpy()`` shares memory and every
optimiser / polyak / ``load_state_dict`` update is in place), so it never goes stale.
On another device ``refresh()`` copies the weights back (the loop calls it after updates).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn


def orthogonal_init(module: nn.Module) -> None:
    for m in module.modules():
        if isinstance(m, nn.Linear):
            nn.init.orthogonal_(m.weight)
            nn.init.zeros_(m.bias)


class MLP(nn.Module):
    """in -> hidden... -> out with ReLU between layers, optional tanh on the output."""

    def __init__(self, in_dim: int, hidden: tuple[int, ...], out_dim: int, out_tanh: bool = False) -> None:
        super().__init__()
        dims = [in_dim, *hidden, out_dim]
        self.linears = nn.ModuleList(nn.Linear(a, b) for a, b in zip(dims[:-1], dims[1:]))
        self.out_tanh = out_tanh
        orthogonal_init(self)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        last = len(self.linears) - 1
        for i, lin in enumerate(self.linears):
            x = lin(x)
            if i < last:
                x = torch.relu(x)
        return torch.tanh(x) if self.out_tanh else x


class TwinCritic(nn.Module):
    """Two independent Q(s, g, a) networks."""

    def __init__(self, in_dim: int, hidden: tuple[int, ...]) -> None:
        super().__init__()
        self.q1 = MLP(in_dim, hidden, 1)
        self.q2 = MLP(in_dim, hidden, 1)

    def forward(self, xa: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.q1(xa).squeeze(-1), self.q2(xa).squeeze(-1)


class GaussianActor(nn.Module):
    """Trunk MLP -> (mean, log_std) per action dimension; log_std clamped."""

    def __init__(self, in_dim: int, hidden: tuple[int, ...], act_dim: int,
                 log_std_min: float, log_std_max: float) -> None:
        super().__init__()
        self.net = MLP(in_dim, hidden, 2 * act_dim)
        self.act_dim = act_dim
        self.log_std_min, self.log_std_max = log_std_min, log_std_max

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        out = self.net(x)
        mean, log_std = out[..., : self.act_dim], out[..., self.act_dim:]
        return mean, log_std.clamp(self.log_std_min, self.log_std_max)

    def sample(self, x: torch.Tensor, generator: torch.Generator | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Reparameterised tanh-Gaussian action and its log-probability."""
        mean, log_std = self(x)
        std = log_std.exp()
        noise = torch.randn(mean.shape, generator=generator, device=mean.device, dtype=mean.dtype)
        u = mean + std * noise
        a = torch.tanh(u)
        # log N(u; mean, std) - log|d tanh(u)/du|, the latter as 2 (log 2 - u - softplus(-2u))
        logp = (-0.5 * noise.pow(2) - log_std - 0.5 * np.log(2 * np.pi)).sum(-1)
        logp = logp - (2.0 * (np.log(2.0) - u - nn.functional.softplus(-2.0 * u))).sum(-1)
        return a, logp


class NumpyMLP:
    """numpy twin of an ``MLP`` for single-observation acting."""

    def __init__(self, mlp: MLP) -> None:
        self.mlp = mlp
        self.out_tanh = mlp.out_tanh
        self.refresh()

    def refresh(self) -> None:
        self.layers = [(lin.weight.detach().cpu().numpy(), lin.bias.detach().cpu().numpy())
                       for lin in self.mlp.linears]

    def __call__(self, x: np.ndarray) -> np.ndarray:
        last = len(self.layers) - 1
        for i, (w, b) in enumerate(self.layers):
            x = w @ x + b
            if i < last:
                np.maximum(x, 0.0, out=x)
        return np.tanh(x) if self.out_tanh else x


def polyak_update(target: nn.Module, online: nn.Module, rate: float) -> None:
    """target <- (1 - rate) * target + rate * online, in place."""
    with torch.no_grad():
        torch._foreach_lerp_(list(target.parameters()), list(online.parameters()), rate)
