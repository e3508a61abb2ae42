"""AGAP's networks (Tables 7–8): goal-state aligner with its reward head, LSTM trunk, actor, twin critics."""

from __future__ import annotations

import math

import torch
from torch import nn
from torch.distributions import Normal

from uc_evt_bench.hievt.agap.config import AGAPConfig

GOAL_VECTOR = 4  # (cx, cy, w, h) when the goal enters as numbers
LOG_STD_RANGE = (-5.0, 2.0)


def _conv_out(size: int, kernel: int, stride: int) -> int:
    return (size - kernel) // stride + 1


def in_planes(cfg: AGAPConfig) -> int:
    """Image planes of the aligner's input: the grey mask, plus the goal box when the goal is "at image level",
    plus the last-seen box with a ``memory_input``."""
    return 1 + (cfg.goal_input == "image") + (cfg.memory_input != "none")


class GoalStateAligner(nn.Module):
    """CNN 8×8-16 S4 → 4×4-32 S2 → FC 256 over the mask and goal planes; the reward head regresses the reward.

    With ``goal_input="vector"`` the goal box's four numbers join the flattened CNN features before FC 256.
    """

    def __init__(self, cfg: AGAPConfig):
        super().__init__()
        side = _conv_out(_conv_out(cfg.obs_size, 8, 4), 4, 2)
        self.goal_as_vector = cfg.goal_input == "vector"
        extra = GOAL_VECTOR if self.goal_as_vector else 0
        self.cnn = nn.Sequential(nn.Conv2d(in_planes(cfg), 16, 8, 4), nn.ReLU(), nn.Conv2d(16, 32, 4, 2), nn.ReLU(),
                                 nn.Flatten(), nn.Linear(32 * side * side + extra, cfg.feature_dim), nn.ReLU())
        self.reward_head = nn.Linear(cfg.feature_dim, 1)  # training only: never feeds the policy

    def forward(self, x: torch.Tensor, goal: torch.Tensor | None = None) -> torch.Tensor:
        """(N, P, S, S) planes [and (N, 4) goal boxes for the vector goal] → (N, feature_dim)."""
        if not self.goal_as_vector:
            return self.cnn(x)
        features = self.cnn[:5](x)  # convolutions and flatten
        return self.cnn[6](self.cnn[5](torch.cat([features, goal.to(features.dtype)], dim=-1)))


def channels_last(frames: torch.Tensor) -> torch.Tensor:
    """(N, P, S, S) frames laid out channels-last, by their strides, for any number of planes P.

    For P = 1 ``frames.contiguous(memory_format=torch.channels_last)`` leaves the strides as they are (a
    one-plane stride is free), torch reads the tensor as NCHW, and on an AVX2 CPU oneDNN then runs a blocked
    direct convolution that rounds otherwise than the AVX-512 CPUs the leaderboard's one-plane entries were
    recorded on (session 21). Laid out NHWC, a one-plane input takes the image-goal input's kernels, and its
    episodes on AVX2 come out bit-identical to those records. For P > 1 the layout is that of
    ``frames.contiguous(memory_format=torch.channels_last)``.
    """
    return torch.empty_like(frames, memory_format=torch.channels_last).copy_(frames)  # strides set even for P = 1


class RecurrentTrunk(nn.Module):
    """The aligner over every frame of a sequence at once, then the LSTM over time."""

    def __init__(self, cfg: AGAPConfig):
        super().__init__()
        self.aligner = GoalStateAligner(cfg)
        self.lstm = nn.LSTM(cfg.feature_dim, cfg.lstm_dim, num_layers=1, batch_first=True)

    def forward(self, x: torch.Tensor, state: tuple[torch.Tensor, torch.Tensor] | None = None,
                goal: torch.Tensor | None = None):
        """(B, T, P, S, S) [, goal (B, T, 4)] → aligned features z (B, T, F), LSTM outputs h (B, T, H), final state."""
        b, t = x.shape[:2]
        frames = channels_last(x.flatten(0, 1))  # ~2× faster conv backward on CPU
        z = self.aligner(frames, None if goal is None else goal.flatten(0, 1)).view(b, t, -1)
        h, state = self.lstm(z, state)
        return z, h, state


def _mlp(n_in: int, hidden: int, n_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(n_in, hidden), nn.ReLU(), nn.Linear(hidden, n_out))


class TanhGaussianActor(nn.Module):
    """Two FC layers to a Gaussian's mean and log-std, squashed by tanh into the [-1, 1] action box."""

    def __init__(self, cfg: AGAPConfig):
        super().__init__()
        self.net = _mlp(cfg.lstm_dim, cfg.head_hidden, 2 * cfg.action_dim)

    def forward(self, h: torch.Tensor, deterministic: bool = False):
        """Action (…, A) and its log-probability (…,) (the mode's log-prob when ``deterministic``)."""
        mean, log_std = self.net(h).chunk(2, dim=-1)
        std = log_std.clamp(*LOG_STD_RANGE).exp()
        u = mean if deterministic else mean + std * torch.randn_like(mean)
        logp = Normal(mean, std).log_prob(u).sum(-1)
        logp = logp - (2.0 * (math.log(2.0) - u - nn.functional.softplus(-2.0 * u))).sum(-1)  # tanh Jacobian
        return torch.tanh(u), logp


class TwinCritic(nn.Module):
    """Q1, Q2 over (LSTM output, action), two FC layers each."""

    def __init__(self, cfg: AGAPConfig):
        super().__init__()
        self.q1 = _mlp(cfg.lstm_dim + cfg.action_dim, cfg.head_hidden, 1)
        self.q2 = _mlp(cfg.lstm_dim + cfg.action_dim, cfg.head_hidden, 1)

    def forward(self, h: torch.Tensor, a: torch.Tensor) -> torch.Tensor:
        """(…, H), (…, A) → (2, …): both critics' values; ``h`` broadcasts over leading action samples."""
        ha = torch.cat([h.expand(*a.shape[:-1], h.shape[-1]), a], dim=-1)
        return torch.stack([self.q1(ha).squeeze(-1), self.q2(ha).squeeze(-1)])
