"""AGAP's networks (Tables 7–8), its inputs and the tensor maths of equation 5, on hand-worked numbers."""

import math

import numpy as np
import pytest
import torch

from uc_evt_bench.hievt.agap import losses
from uc_evt_bench.hievt.agap.config import AGAPConfig
from uc_evt_bench.hievt.agap.inputs import goal_plane, grey, planes
from uc_evt_bench.hievt.agap.networks import RecurrentTrunk, TanhGaussianActor, TwinCritic
from uc_evt_bench.world.categories import PALETTE

CFG = AGAPConfig()


def test_inputs_grey_mask_and_goal_plane():
    g = grey(PALETTE[None, :, :])[0]
    assert g[0] == 0 and g[1] == 255 and len(set(g.tolist())) == len(PALETTE)  # target white, categories apart
    plane = goal_plane(torch.tensor([0.5, 0.5, 0.5, 0.5]), 4)  # pixel centres 0.125 .. 0.875: the middle 2×2
    assert plane.tolist() == [[0, 0, 0, 0], [0, 1, 1, 0], [0, 1, 1, 0], [0, 0, 0, 0]]
    x = planes(torch.full((3, 64, 64), 255, dtype=torch.uint8), torch.tensor([0.5, 0.5, 0.1, 0.2]).expand(3, 4))
    # centres within ±0.05 and ±0.1 of 0.5
    assert x.shape == (3, 2, 64, 64) and x[:, 0].eq(1).all() and x[0, 1].sum() == 6 * 12


def test_layers_are_the_papers():
    trunk = RecurrentTrunk(CFG)
    conv1, conv2, fc = trunk.aligner.cnn[0], trunk.aligner.cnn[2], trunk.aligner.cnn[5]
    assert (conv1.out_channels, conv1.kernel_size, conv1.stride) == (16, (8, 8), (4, 4))
    assert (conv2.out_channels, conv2.kernel_size, conv2.stride) == (32, (4, 4), (2, 2))
    assert (fc.in_features, fc.out_features) == (32 * 6 * 6, 256)
    assert (trunk.lstm.input_size, trunk.lstm.hidden_size, trunk.lstm.num_layers) == (256, 64, 1)
    assert trunk.aligner.reward_head.in_features == 256 and trunk.aligner.reward_head.out_features == 1
    z, h, (hn, cn) = trunk(torch.rand(2, 5, 2, 64, 64))
    assert z.shape == (2, 5, 256) and h.shape == (2, 5, 64) and hn.shape == (1, 2, 64)


def test_actor_and_critics():
    torch.manual_seed(0)
    actor, critic = TanhGaussianActor(CFG), TwinCritic(CFG)
    h = torch.randn(7, 64) * 5
    a, logp = actor(h)
    assert a.shape == (7, 2) and a.abs().max() <= 1 and torch.isfinite(logp).all() and logp.shape == (7,)
    mode, _ = actor(h, deterministic=True)
    assert torch.equal(mode, actor(h, deterministic=True)[0])
    assert critic(h, a).shape == (2, 7)
    assert critic(h, torch.rand(10, 7, 2)).shape == (2, 10, 7)  # h broadcasts over sampled actions


def test_reward_regression_reaches_only_the_aligner():
    trunk, actor, critic = RecurrentTrunk(CFG), TanhGaussianActor(CFG), TwinCritic(CFG)
    z, h, _ = trunk(torch.rand(2, 3, 2, 64, 64))
    losses.reward_regression_loss(trunk.aligner.reward_head(z).squeeze(-1), torch.rand(2, 3)).backward()
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in trunk.aligner.parameters())
    assert all(p.grad is None for m in (trunk.lstm, actor, critic) for p in m.parameters())


def test_soft_bellman_target_and_loss():
    y = losses.soft_bellman_target(torch.tensor([1.0, 1.0]), torch.tensor([False, True]), torch.tensor([2.0, 2.0]),
                                   torch.tensor([-1.0, -1.0]), 0.5, 0.9)
    assert y.tolist() == pytest.approx([1 + 0.9 * (2 + 0.5), 1.0])
    q = torch.tensor([[1.0, 2.0], [3.0, 3.0]])  # two critics, two states
    assert losses.bellman_loss(q, torch.tensor([1.0, 1.0])).item() == pytest.approx(0.5 * (0.5 + 4.0))


def test_cql_logsumexp_of_a_constant_q_is_its_integral():
    # Q ≡ c on [-1, 1]^2: log ∫ exp(Q) da = c + 2 log 2, whatever the samples, when logp is the uniform density
    c, n = 0.7, 10
    q = torch.full((2, n, 3), c)
    logp = torch.full((n, 3), -2 * math.log(2.0))
    lse = losses.cql_logsumexp(q, q, logp, q, logp, action_dim=2)
    assert lse.shape == (2, 3) and torch.allclose(lse, torch.tensor(c + 2 * math.log(2.0)))
    assert losses.cql_penalty(lse, torch.full((2, 3), c)).item() == pytest.approx(2 * 2 * math.log(2.0))


def test_actor_and_alpha_losses():
    assert losses.actor_loss(torch.tensor([1.0, 3.0]), torch.tensor([-1.0, 1.0]), 0.5).item() == pytest.approx(-2.0)
    log_alpha = torch.tensor(0.0, requires_grad=True)
    losses.alpha_loss(log_alpha, torch.tensor([-1.0]), -2.0).backward()
    assert log_alpha.grad.item() == pytest.approx(3.0)  # entropy 1 > target -2: lower alpha
    assert np.isfinite(log_alpha.grad.item())
