"""Goal-conditioned CQL-SAC over LSTM sequences: one update of the aligner, LSTM, twin critics, actor and alpha.

Sharing: the aligner and LSTM run once over the L + 1 frames of each sequence; their outputs serve as s for
steps 0..L-1 and as s' for steps 1..L. With a burn-in the trunk first runs, without gradients, over the
observations before the sequence, which then starts from the LSTM state they leave. The critic, conservative
and reward-regression losses train the trunk; the actor and the targets read its outputs detached (as DrQ /
SAC-AE do with a shared encoder), so the target needs no second encoder pass: only the critic heads have
Polyak targets.
"""

from __future__ import annotations

import copy
import dataclasses
import math

import torch

from uc_evt_bench.hievt.agap import losses
from uc_evt_bench.hievt.agap.config import AGAPConfig, CQLConfig
from uc_evt_bench.hievt.agap.inputs import network_input
from uc_evt_bench.hievt.agap.networks import RecurrentTrunk, TanhGaussianActor, TwinCritic
from uc_evt_bench.hievt.agap.replay import SequenceBatch


class CQLSAC:
    """The learner; ``update`` takes one batch of sequences and returns its losses as floats."""

    def __init__(self, agap: AGAPConfig, cql: CQLConfig, seed: int = 0):
        torch.manual_seed(seed)
        self.agap, self.cfg = agap, cql
        self.trunk, self.actor, self.critic = RecurrentTrunk(agap), TanhGaussianActor(agap), TwinCritic(agap)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
        self.log_alpha = torch.tensor(math.log(cql.init_alpha), requires_grad=True)
        self.target_entropy = -float(agap.action_dim)
        self.critic_opt = torch.optim.Adam([*self.trunk.parameters(), *self.critic.parameters()], lr=cql.lr)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=cql.lr)
        self.alpha_opt = torch.optim.Adam([self.log_alpha], lr=cql.lr)

    def update(self, batch: SequenceBatch) -> dict[str, float]:
        cfg, n, a_dim = self.cfg, self.cfg.cql_n_actions, self.agap.action_dim
        if batch.action.shape[1] != cfg.seq_len + cfg.burn_in:
            raise ValueError(f"sequences must have seq_len + burn_in = {cfg.seq_len + cfg.burn_in} transitions, "
                             f"got {batch.action.shape[1]}")
        state = None
        if cfg.burn_in:  # the LSTM state after the burn-in observations, which the losses do not see
            head, batch = batch.split_burn_in(cfg.burn_in)
            with torch.no_grad():
                x, goal = self._input(head)
                _, _, state = self.trunk(x, goal=goal)
        if self.agap.action_scale != 1.0:  # the teacher's commands in the actor's units (the burn-in's unused)
            batch = dataclasses.replace(batch, action=batch.action * self.agap.action_scale)
        x, goal = self._input(batch)
        z, h, _ = self.trunk(x, state, goal=goal)
        predicted_iou = self.trunk.aligner.reward_head(z).squeeze(-1)
        hs, hn = h[:, :-1], h[:, 1:].detach()
        hs_fixed = hs.detach()
        alpha = self.log_alpha.exp().detach()

        with torch.no_grad():
            a_next, logp_next = self.actor(hn)
            target = losses.soft_bellman_target(batch.reward, batch.terminated,
                                                self.critic_target(hn, a_next).min(0).values, logp_next, alpha,
                                                cfg.gamma)
            a_pi, logp_pi = self.actor(hs_fixed.expand(n, *hs.shape))
            a_pi_next, logp_pi_next = self.actor(hn.expand(n, *hn.shape))
            a_uniform = torch.rand(n, *hs.shape[:-1], a_dim) * 2.0 - 1.0
        q_data = self.critic(hs, batch.action)
        logsumexp_q = losses.cql_logsumexp(self.critic(hs, a_uniform), self.critic(hs, a_pi), logp_pi,
                                           self.critic(hs, a_pi_next), logp_pi_next, a_dim)
        bellman = losses.bellman_loss(q_data, target)
        conservative = losses.cql_penalty(logsumexp_q, q_data)
        aux = losses.reward_regression_loss(predicted_iou, batch.iou)  # reaches only the aligner and its head
        self.critic_opt.zero_grad(set_to_none=True)
        (bellman + cfg.cql_weight * conservative + cfg.aux_weight * aux).backward()
        self.critic_opt.step()

        self.critic.requires_grad_(False)  # the actor's loss moves the actor only
        action, logp = self.actor(hs_fixed)
        actor = losses.actor_loss(self.critic(hs_fixed, action).min(0).values, logp, alpha)
        if cfg.bc_weight > 0:
            mode, _ = self.actor(hs_fixed, deterministic=True)
            actor = actor + cfg.bc_weight * losses.behaviour_cloning_loss(mode, batch.action, batch.teacher)
        self.actor_opt.zero_grad(set_to_none=True)
        actor.backward()
        self.actor_opt.step()
        self.critic.requires_grad_(True)

        if cfg.learn_alpha:
            temperature = losses.alpha_loss(self.log_alpha, logp, self.target_entropy)
            self.alpha_opt.zero_grad(set_to_none=True)
            temperature.backward()
            self.alpha_opt.step()
        with torch.no_grad():
            for p, tp in zip(self.critic.parameters(), self.critic_target.parameters()):
                tp.lerp_(p, cfg.tau)
        return {"bellman": bellman.item(), "cql": conservative.item(), "aux_mse": aux.item(),
                "actor": actor.item(), "alpha": alpha.item(), "q_data": q_data.mean().item(),
                "entropy": -logp.mean().item()}

    def _input(self, batch: SequenceBatch):
        """The trunk's input for a batch's observations, as the network config says."""
        seen = None
        if self.agap.memory_input != "none":
            if batch.seen is None:
                raise ValueError(f"memory_input {self.agap.memory_input!r} needs batches with the last-seen boxes "
                                 "(OfflineData.sample)")
            seen = batch.seen
        return network_input(self.agap.goal_input, batch.grey, batch.goal_box, self.agap.mask_input, seen)

    _MODULES = ("trunk", "actor", "critic", "critic_target", "critic_opt", "actor_opt", "alpha_opt")

    def state_dict(self) -> dict:
        out = {name: getattr(self, name).state_dict() for name in self._MODULES}
        out["log_alpha"] = self.log_alpha.detach().clone()
        return out

    def load_state_dict(self, state: dict) -> None:
        for name in self._MODULES:
            getattr(self, name).load_state_dict(state[name])
        with torch.no_grad():
            self.log_alpha.copy_(state["log_alpha"])
