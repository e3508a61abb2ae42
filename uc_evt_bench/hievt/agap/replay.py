"""The offline dataset in memory (grey masks, goal boxes, IoUs, actions, rewards) and the sequence sampler."""

from __future__ import annotations

from dataclasses import dataclass, fields

import minari
import numpy as np
import torch
from tqdm import tqdm

from uc_evt_bench.hievt.agap.config import MEMORY_INPUTS, REWARDS
from uc_evt_bench.hievt.agap.inputs import grey, last_seen, turned_last_seen
from uc_evt_bench.task.reward import tracking_reward


def polar_rewards(infos) -> tuple[np.ndarray, np.ndarray]:
    """Table 3's "rho/theta reward" from an episode's recorded ground truth (T + 1 rows of infos):
    per-observation values (the reward head's target) and per-transition rewards, the latter taking the goal
    the action was chosen for (row t) and the distance and bearing it led to (row t + 1), as equation 4 does."""
    rho, theta = np.asarray(infos["rho"], np.float64), np.asarray(infos["theta"], np.float64)
    goal_rho, goal_theta = np.asarray(infos["goal_rho"], np.float64), np.asarray(infos["goal_theta"], np.float64)
    per_obs = np.array([tracking_reward(*v) for v in zip(rho, theta, goal_rho, goal_theta)], dtype=np.float32)
    per_step = np.array([tracking_reward(*v) for v in zip(rho[1:], theta[1:], goal_rho[:-1], goal_theta[:-1])],
                        dtype=np.float32)
    return per_obs, per_step


@dataclass
class SequenceBatch:
    """B sequences of L transitions: L + 1 observations each, so every frame is encoded once."""

    grey: torch.Tensor  # (B, L + 1, S, S) uint8
    goal_box: torch.Tensor  # (B, L + 1, 4)
    iou: torch.Tensor  # (B, L + 1) IoU of each observation with its goal: the reward head's target
    action: torch.Tensor  # (B, L, 2)
    reward: torch.Tensor  # (B, L) IoU after each action (equation 4)
    terminated: torch.Tensor  # (B, L) bool
    teacher: torch.Tensor  # (B, L) bool: the action is the teacher's own, not one of its random bursts
    # The target's last-seen box (B, L + 1, 4) and its plane's value (B, L + 1) (``inputs.last_seen``), for
    # ``memory_input="last-seen"``; None where a batch is made without them.
    seen_box: torch.Tensor | None = None
    seen_weight: torch.Tensor | None = None

    @property
    def seen(self) -> tuple[torch.Tensor, torch.Tensor] | None:
        return None if self.seen_box is None else (self.seen_box, self.seen_weight)

    def split_burn_in(self, n: int) -> tuple["SequenceBatch", "SequenceBatch"]:
        """The first ``n`` observations (as a batch of observations alone: its per-transition fields are empty),
        to burn the LSTM in on, and the batch of the last L - n transitions, whose first observation follows
        them."""
        if not 0 <= n < self.action.shape[1]:
            raise ValueError(f"burn-in of {n} observations needs sequences of more transitions, "
                             f"got {self.action.shape[1]}")
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        head = {k: None if v is None else v[:, :n] for k, v in values.items()}
        rest = {k: None if v is None else v[:, n:] for k, v in values.items()}
        head.update({k: v[:, :0] for k, v in values.items() if k in _PER_TRANSITION})
        return SequenceBatch(**head), SequenceBatch(**rest)


_PER_TRANSITION = ("action", "reward", "terminated", "teacher")


class OfflineData:
    """All episodes concatenated; per-observation arrays, with a zero pad where the last observation has no action."""

    def __init__(self, grey_masks, goal_box, iou, action, reward, terminated, episode_start, episode_steps,
                 teacher=None, seen_box=None, seen_weight=None):
        self.grey, self.goal_box, self.iou = grey_masks, goal_box, iou
        self.action, self.reward, self.terminated = action, reward, terminated
        self.teacher = np.ones(len(action), bool) if teacher is None else teacher
        self.episode_start, self.episode_steps = episode_start, episode_steps
        if seen_box is None:  # from the masks, episode by episode (0.6 s per 100 k steps, measured)
            parts = [last_seen(grey_masks[s:s + t + 1]) for s, t in zip(episode_start, episode_steps)]
            seen_box = np.concatenate([b for b, _ in parts]) if parts else np.zeros((0, 4), np.float32)
            seen_weight = np.concatenate([w for _, w in parts]) if parts else np.zeros(0, np.float32)
        self.seen_box, self.seen_weight = seen_box, seen_weight

    @classmethod
    def from_minari(cls, ds: minari.MinariDataset, progress: bool = False, reward: str = "iou",
                    memory_input: str = "none") -> "OfflineData":
        """``reward``: "iou" (the recorded equation-4 rewards) or "polar" (:func:`polar_rewards`); ``iou`` then
        holds the per-observation polar values, so the reward head regresses the reward that is learnt.
        ``memory_input="last-seen-turned"``: the last-seen boxes follow the recorded turn commands
        (``inputs.turned_last_seen``, about 9 s per 100 k steps); otherwise they are :func:`last_seen`'s."""
        if reward not in REWARDS:
            raise ValueError(f"reward must be one of {REWARDS}, got {reward!r}")
        if memory_input not in MEMORY_INPUTS:
            raise ValueError(f"memory_input must be one of {MEMORY_INPUTS}, got {memory_input!r}")
        turned = memory_input == "last-seen-turned"
        seen_box, seen_weight = [], []
        g, box, iou, act, rew, term, teacher, starts, steps = [], [], [], [], [], [], [], [], []
        offset = 0
        for ep in tqdm(ds.iterate_episodes(), total=ds.total_episodes, desc="load", disable=not progress):
            t = len(ep.rewards)
            g.append(grey(ep.observations["mask"]))
            box.append(ep.observations["goal_box"].astype(np.float32))
            if reward == "iou":
                per_obs, per_step = np.asarray(ep.infos["iou"], dtype=np.float32), ep.rewards
            else:
                per_obs, per_step = polar_rewards(ep.infos)
            iou.append(per_obs)
            act.append(np.concatenate([ep.actions, np.zeros((1, ep.actions.shape[1]))]).astype(np.float32))
            rew.append(np.append(per_step, 0.0).astype(np.float32))
            term.append(np.append(ep.terminations, False))
            # Row t of the per-observation info says whether action t was a noise action (the last row: none).
            teacher.append(~np.asarray(ep.infos["random_action"], bool))
            if turned:
                b, w = turned_last_seen(g[-1], act[-1][:, 1])
                seen_box.append(b)
                seen_weight.append(w)
            starts.append(offset)
            steps.append(t)
            offset += t + 1
        return cls(np.concatenate(g), np.concatenate(box), np.concatenate(iou), np.concatenate(act),
                   np.concatenate(rew), np.concatenate(term), np.asarray(starts), np.asarray(steps),
                   np.concatenate(teacher), *((np.concatenate(seen_box), np.concatenate(seen_weight)) if turned
                                             else (None, None)))

    @classmethod
    def concatenate(cls, parts: list["OfflineData"]) -> "OfflineData":
        """The parts' episodes one after the other (each part's episode starts offset by the rows before it)."""
        if not parts:
            raise ValueError("concatenate needs at least one dataset")
        if len(parts) == 1:
            return parts[0]
        sides = {p.grey.shape[1:] for p in parts}
        if len(sides) != 1:
            raise ValueError(f"the datasets' masks differ in size: {sorted(sides)}")
        offsets = np.cumsum([0] + [len(p.action) for p in parts[:-1]])
        cat = lambda name: np.concatenate([getattr(p, name) for p in parts])  # noqa: E731
        return cls(cat("grey"), cat("goal_box"), cat("iou"), cat("action"), cat("reward"), cat("terminated"),
                   np.concatenate([p.episode_start + o for p, o in zip(parts, offsets)]), cat("episode_steps"),
                   cat("teacher"), cat("seen_box"), cat("seen_weight"))

    @property
    def total_steps(self) -> int:
        return int(self.episode_steps.sum())

    def sequence_starts(self, seq_len: int) -> np.ndarray:
        """Every first-observation index of a window of ``seq_len`` transitions inside one episode.

        Episodes shorter than ``seq_len`` give none; windows that end on a terminal step are included.
        """
        starts = [s + np.arange(t - seq_len + 1) for s, t in zip(self.episode_start, self.episode_steps)
                  if t >= seq_len]
        if not starts:
            raise ValueError(f"no episode has {seq_len} steps: collect more data or shorten seq_len")
        return np.concatenate(starts)

    def sample(self, rng: np.random.Generator, starts: np.ndarray, batch_size: int, seq_len: int) -> SequenceBatch:
        first = starts[rng.integers(len(starts), size=batch_size)]
        obs = first[:, None] + np.arange(seq_len + 1)  # (B, L + 1)
        tr = obs[:, :-1]
        return SequenceBatch(torch.from_numpy(self.grey[obs]), torch.from_numpy(self.goal_box[obs]),
                             torch.from_numpy(self.iou[obs]), torch.from_numpy(self.action[tr]),
                             torch.from_numpy(self.reward[tr]), torch.from_numpy(self.terminated[tr]),
                             torch.from_numpy(self.teacher[tr]), torch.from_numpy(self.seen_box[obs]),
                             torch.from_numpy(self.seen_weight[obs]))
