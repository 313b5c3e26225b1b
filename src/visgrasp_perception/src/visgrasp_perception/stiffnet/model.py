"""StiffNET: stiffness network f_theta + bias b_theta, margin network h_phi, and the losses."""

import math

import torch
from torch import nn
from torch.nn import functional as F

LOG_EPS = 1e-9  # epsilon in log(k* + eps), GPa


class StiffNet(nn.Module):
    """l_hat(x) = f_theta(z) + b_theta, the natural log of Young's modulus in GPa."""

    def __init__(
        self,
        in_dim: int,
        hidden: tuple[int, ...] = (256, 128),
        dropout: float = 0.1,
        init_bias: float = 0.0,
    ):
        super().__init__()
        layers: list[nn.Module] = []
        width = in_dim
        for size in hidden:
            layers += [nn.Linear(width, size), nn.GELU(), nn.Dropout(dropout)]
            width = size
        layers.append(nn.Linear(width, 1, bias=False))
        self.f = nn.Sequential(*layers)
        self.bias = nn.Parameter(torch.tensor(float(init_bias)))
        self.in_dim = in_dim
        self.hidden = tuple(hidden)
        self.dropout = dropout

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        return self.f(z).squeeze(-1) + self.bias


class MarginNet(nn.Module):
    """m_hat = floor + softplus(h_phi([z1; z2; dl*])) > floor > 0, used only in training."""

    def __init__(self, in_dim: int, hidden: int = 64, floor: float = 0.1, init_margin: float = 0.5):
        super().__init__()
        if floor <= 0:
            raise ValueError("margin floor must be positive")
        self.h = nn.Sequential(nn.Linear(2 * in_dim + 1, hidden), nn.GELU(), nn.Linear(hidden, 1))
        self.floor = float(floor)
        # start near init_margin: softplus^-1(init_margin - floor)
        excess = max(init_margin - floor, 1e-3)
        with torch.no_grad():
            self.h[-1].bias.fill_(math.log(math.expm1(excess)))

    def forward(
        self, z1: torch.Tensor, z2: torch.Tensor, delta_log_star: torch.Tensor
    ) -> torch.Tensor:
        u = torch.cat([z1, z2, delta_log_star.unsqueeze(-1)], dim=-1)
        return self.floor + F.softplus(self.h(u).squeeze(-1))


def rank_loss(
    l_a: torch.Tensor,
    l_b: torch.Tensor,
    harder: torch.Tensor,
    margin: torch.Tensor,
    beta: torch.Tensor,
) -> torch.Tensor:
    """mean beta_p [m_p - y_p (l_a - l_b)]_+ with y_p = +1 when a is harder."""
    if l_a.numel() == 0:
        return l_a.new_zeros(())
    return (beta * F.relu(margin - harder * (l_a - l_b))).mean()


def reg_loss(
    l_pred: torch.Tensor,
    k_true_gpa: torch.Tensor,
    delta: float = 1.0,
    weight: torch.Tensor | None = None,
) -> torch.Tensor:
    """Huber(l_hat(x_q), log(k*_q + eps)), optionally a weighted mean over q."""
    if l_pred.numel() == 0:
        return l_pred.new_zeros(())
    per_item = F.huber_loss(l_pred, torch.log(k_true_gpa + LOG_EPS), delta=delta, reduction="none")
    if weight is None:
        return per_item.mean()
    return (weight * per_item).sum() / weight.sum()


def mode_loss(
    l_pred: torch.Tensor, rigid: torch.Tensor, log_threshold: float, temperature: float = 1.0
) -> torch.Tensor:
    """Logistic loss of the deformable/rigid side: BCE(sigmoid((l_hat - log k_thr) / T), rigid)."""
    if l_pred.numel() == 0:
        return l_pred.new_zeros(())
    logits = (l_pred - log_threshold) / temperature
    return F.binary_cross_entropy_with_logits(logits, rigid.to(l_pred.dtype))


def total_loss(
    l_rank: torch.Tensor,
    l_reg: torch.Tensor,
    lambda_rank: float,
    lambda_reg: float,
    l_mode: torch.Tensor | None = None,
    lambda_mode: float = 0.0,
) -> torch.Tensor:
    loss = lambda_rank * l_rank + lambda_reg * l_reg
    if l_mode is not None and lambda_mode:
        loss = loss + lambda_mode * l_mode
    return loss
