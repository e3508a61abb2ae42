"""The tensor maths of goal-conditioned CQL-SAC (equation 5) and the auxiliary reward regression, as pure functions.

Every state carries its own goal (the goal plane is part of the input), so the paper's sum of per-goal losses
over the goals of a batch is, up to a constant factor, the mean over the batch taken here.
"""

from __future__ import annotations

import math

import torch


def soft_bellman_target(reward: torch.Tensor, terminated: torch.Tensor, q_next_min: torch.Tensor,
                        logp_next: torch.Tensor, alpha: float | torch.Tensor, gamma: float) -> torch.Tensor:
    """y = r + γ (1 - done) (min_i Q_target^i(s', a') - α log π(a'|s')), a' ~ π(s')."""
    return reward + gamma * (1.0 - terminated.float()) * (q_next_min - alpha * logp_next)


def bellman_loss(q: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Σ_i ½ E[(Q^i(s, a) - y)²] over the critics stacked in ``q``'s first axis."""
    return 0.5 * ((q - target.detach()) ** 2).mean(dim=tuple(range(1, q.dim()))).sum()


def cql_logsumexp(q_uniform: torch.Tensor, q_pi: torch.Tensor, logp_pi: torch.Tensor, q_pi_next: torch.Tensor,
                  logp_pi_next: torch.Tensor, action_dim: int) -> torch.Tensor:
    """Importance-sampled log Σ_a exp Q(s, a) from N uniform actions and N actions of π at s and at s'.

    ``q_*``: (critics, N, …) values at s; ``logp_*``: (N, …). Uniform density on [-1, 1]^A is 2^-A.
    Returns (critics, …).
    """
    log_uniform = -action_dim * math.log(2.0)
    cat = torch.cat([q_uniform - log_uniform, q_pi - logp_pi.detach(), q_pi_next - logp_pi_next.detach()], dim=1)
    return torch.logsumexp(cat, dim=1) - math.log(cat.shape[1])


def cql_penalty(logsumexp_q: torch.Tensor, q_data: torch.Tensor) -> torch.Tensor:
    """CQL(H): Σ_i E_s[log Σ_a exp Q^i(s, a) - Q^i(s, a_data)]: pushes down unseen actions, up the teacher's.

    Equation 5 writes the second expectation under π; we follow CQL (Kumar et al. 2020), which the paper
    extends, where it is under the data: with π the term would not be conservative.
    """
    return (logsumexp_q - q_data).mean(dim=tuple(range(1, q_data.dim()))).sum()


def actor_loss(q_min: torch.Tensor, logp: torch.Tensor, alpha: float | torch.Tensor) -> torch.Tensor:
    """SAC: E[α log π(a|s) - min_i Q^i(s, a)], a ~ π(s)."""
    return (alpha * logp - q_min).mean()


def behaviour_cloning_loss(mode: torch.Tensor, data_action: torch.Tensor, teacher: torch.Tensor) -> torch.Tensor:
    """Mean squared distance of the policy's mode from the data's action over the teacher's own steps.

    The teacher's random bursts are left out: averaged in, their uniform actions (mean 0) would pull the
    clone's commands towards standing still by their share of the data (about 31 %).
    """
    weight = teacher.to(mode.dtype)
    return (((mode - data_action) ** 2).sum(-1) * weight).sum() / weight.sum().clamp(min=1.0)


def alpha_loss(log_alpha: torch.Tensor, logp: torch.Tensor, target_entropy: float) -> torch.Tensor:
    """SAC v2 temperature loss: drives the policy's entropy towards ``target_entropy``."""
    return -(log_alpha * (logp.detach() + target_entropy)).mean()


def reward_regression_loss(predicted: torch.Tensor, iou: torch.Tensor) -> torch.Tensor:
    """L_reg = MSE(r, r̂) (§3.2, auxiliary reward regression)."""
    return torch.nn.functional.mse_loss(predicted, iou)
