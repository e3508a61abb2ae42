"""AGAP's configuration: the network (Tables 7–8), the algorithm (Table 7, equation 5) and a training run."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Any

from uc_evt_bench.data import DEFAULT_DATASET_ID

GOAL_INPUTS = ("image", "vector", "none")
MASK_INPUTS = ("categories", "target")
REWARDS = ("iou", "polar")
MEMORY_INPUTS = ("none", "last-seen", "last-seen-turned")


@dataclass(frozen=True)
class AGAPConfig:
    """The network. The aligner's layers are the paper's (8×8-16 S4, 4×4-32 S2, FC 256); sizes here are the rest."""

    obs_size: int = 64  # mask side [px]; the aligner's flatten size follows from it
    feature_dim: int = 256  # aligner output = LSTM input = reward-head input (Table 7)
    lstm_dim: int = 64  # LSTM hidden and output size, one layer (Table 7)
    head_hidden: int = 64  # hidden width of the actor's and each critic's two FC layers
    action_dim: int = 2  # [linear, angular], the env's order
    # How the goal reaches the aligner: "image" (a plane beside the mask, the paper's AGAP), "vector" (the box's
    # 4 numbers beside the CNN features, Table 3's ablation) or "none" (no goal: one ensembled-RL member).
    goal_input: str = "image"
    # What of the mask the aligner sees: "categories" (every category's grey level: target 255, the rest 96–124)
    # or "target" (the target's silhouette alone, 1/0), which leaves no scene context to tie distance to.
    mask_input: str = "categories"
    # Not in the paper: the actor's units are this times the env's command. Training multiplies the data's actions
    # by it and acting divides the actor's by it (clipped to the env's [-1, 1]), so below 1 the tanh-squashed actor
    # reaches the teacher's full-rate commands at a finite mean. 1: the paper's (the actor's ±1 is the env's).
    action_scale: float = 1.0
    # Not in the paper: "last-seen" adds a third plane, the target's box in the last mask that showed it, at a
    # value that halves every ``inputs.SEEN_HALF_LIFE`` steps since (``inputs.last_seen``): a memory of where the
    # target went that does not hang on the LSTM, whose training windows are 20 steps. "last-seen-turned": that
    # box moved across the view by the tracker's own turn commands since (``inputs.turned_box``), so it stays
    # where the target was left as the tracker turns. "none": the paper's input.
    memory_input: str = "none"

    def __post_init__(self):
        if self.goal_input not in GOAL_INPUTS:
            raise ValueError(f"goal_input must be one of {GOAL_INPUTS}, got {self.goal_input!r}")
        if self.mask_input not in MASK_INPUTS:
            raise ValueError(f"mask_input must be one of {MASK_INPUTS}, got {self.mask_input!r}")
        if self.memory_input not in MEMORY_INPUTS:
            raise ValueError(f"memory_input must be one of {MEMORY_INPUTS}, got {self.memory_input!r}")
        if not 0.5 <= self.action_scale <= 1.0:
            raise ValueError(f"action_scale must be in [0.5, 1] (the actor's ±1 as a share of the env's), "
                             f"got {self.action_scale!r}")


@dataclass(frozen=True)
class CQLConfig:
    """Goal-conditioned CQL-SAC. Defaults are the paper's where it gives them (lr, γ, batch, sequence length)."""

    lr: float = 3e-5  # Adam, every network and the temperature (Table 7)
    gamma: float = 0.99  # discount (Table 7)
    batch_size: int = 128  # sequences per update (Table 7)
    seq_len: int = 20  # transitions per sequence, the "LSTM update step" (Table 7)
    # Not in the paper: observations run through the trunk before each sequence, without gradients or losses,
    # so the LSTM state the losses see has a past, as it has when acting (R2D2's burn-in, Kapturowski et al.
    # 2019, from a zero state since no state is stored). 0: off (each sequence starts from a zero state).
    burn_in: int = 0
    tau: float = 0.005  # Polyak rate of the target critics
    cql_weight: float = 5.0  # weight of the conservative term (CQL's min_q_weight)
    cql_n_actions: int = 10  # actions of each kind (uniform, π(s), π(s')) in the log-sum-exp estimate
    aux_weight: float = 1.0  # weight of the reward-regression MSE
    # Not in the paper: weight of a behaviour-cloning term in the actor's loss, the squared distance from the
    # policy's mode to the teacher's action on the teacher's own steps (TD3+BC, Fujimoto & Gu 2021). 0: off.
    bc_weight: float = 0.0
    # Not in the paper: each sequence's mask and goal planes shifted together by up to this many pixels
    # (DrQ's random shift, ``augment.random_shift``). 0: off.
    shift_px: int = 0
    # Not in the paper: with this probability a sequence has its target hidden for a while behind a box of
    # obstacle grey drawn over it (``augment.random_occlusion``), up to ``occlude_steps`` observations; the
    # last-seen plane, where there is one, as acting would make it. 0: off.
    occlude_prob: float = 0.0
    occlude_steps: int = 20
    # Not in the paper: with this probability a sequence is seen in a left-right mirror, its masks and boxes
    # flipped and its turn commands negated (``augment.random_mirror``). 0: off.
    mirror_prob: float = 0.0
    init_alpha: float = 0.1  # initial entropy coefficient
    learn_alpha: bool = True  # tune alpha towards the target entropy -action_dim (SAC v2)
    # The reward learnt from (and regressed by the reward head): "iou" (equation 4, the paper's AGAP) or
    # "polar" (the env's rho/theta formula from the recorded ground truth, Table 3's ablation).
    reward: str = "iou"

    def __post_init__(self):
        if not self.bc_weight >= 0.0:
            raise ValueError(f"bc_weight must be >= 0, got {self.bc_weight!r}")
        if not (isinstance(self.burn_in, int) and self.burn_in >= 0):
            raise ValueError(f"burn_in must be an int >= 0 observations, got {self.burn_in!r}")
        if not (isinstance(self.shift_px, int) and 0 <= self.shift_px < 16):
            raise ValueError(f"shift_px must be an int in [0, 16) pixels, got {self.shift_px!r}")
        if not 0.0 <= self.occlude_prob <= 1.0:
            raise ValueError(f"occlude_prob must be a probability in [0, 1], got {self.occlude_prob!r}")
        if not 0.0 <= self.mirror_prob <= 1.0:
            raise ValueError(f"mirror_prob must be a probability in [0, 1], got {self.mirror_prob!r}")
        if not (isinstance(self.occlude_steps, int) and self.occlude_steps >= 1):
            raise ValueError(f"occlude_steps must be an int >= 1 observations, got {self.occlude_steps!r}")
        if self.reward not in REWARDS:
            raise ValueError(f"reward must be one of {REWARDS}, got {self.reward!r}")


@dataclass(frozen=True)
class TrainConfig:
    """One training run: data, budget, logging; ``agap`` and ``cql`` are the network and the algorithm."""

    # One Minari dataset id, or several (a tuple) to train on all their episodes together.
    dataset_id: str | tuple[str, ...] = DEFAULT_DATASET_ID
    datasets_root: str | None = None  # Minari's datasets folder; None: $MINARI_DATASETS_PATH or ~/.minari/datasets
    run_dir: str = "runs/agap"  # log.csv, curves.png, checkpoint.pt, policy.pt
    updates: int = 20_000  # gradient updates in all
    log_every: int = 50  # updates per CSV row (losses averaged over them)
    eval_every: int = 1_000  # updates between evaluations (0: none)
    eval_episodes: int = 4  # episodes per evaluation
    eval_env_id: str = "UCEVT-FlexibleRoom-v0"
    eval_max_steps: int = 500  # episode horizon of the evaluation env
    checkpoint_every: int = 500  # updates between checkpoints (also written at the end)
    snapshot_every: int = 1_000  # keep policy_<update>.pt this often (0: none), to choose among on held-out seeds
    plot: bool = True  # redraw curves.png at each evaluation and at the end
    seed: int = 0
    threads: int = 1  # torch intra-op threads: 1 is fastest on a shared 2-core machine (measured), 2 when idle
    agap: AGAPConfig = field(default_factory=AGAPConfig)
    cql: CQLConfig = field(default_factory=CQLConfig)

    def __post_init__(self):
        ids = (self.dataset_id,) if isinstance(self.dataset_id, str) else tuple(self.dataset_id)
        if not ids or not all(isinstance(i, str) and i for i in ids):
            raise ValueError(f"dataset_id must be a Minari dataset id or a list of them, got {self.dataset_id!r}")
        if len(set(ids)) != len(ids):
            raise ValueError(f"dataset_id lists a dataset twice: {list(ids)}")
        for least, names in ((1, ("updates", "log_every", "eval_episodes", "eval_max_steps", "checkpoint_every",
                                  "threads")), (0, ("eval_every", "snapshot_every", "seed"))):
            for name in names:
                value = getattr(self, name)
                if isinstance(value, bool) or not isinstance(value, int) or value < least:
                    raise ValueError(f"{name} must be an int >= {least}, got {value!r}")
        if self.cql.occlude_prob > 0 and self.agap.memory_input == "last-seen-turned":
            # the augmentation carries the hidden target's last-seen box unturned (augment._carried_memory), where
            # acting turns it with each turn command: training would read another plane than acting does
            raise ValueError("occlude_prob > 0 needs memory_input 'none' or 'last-seen', not 'last-seen-turned'")
        # one id stays a string, so runs and policy files from before several were allowed compare equal
        object.__setattr__(self, "dataset_id", ids[0] if len(ids) == 1 else ids)

    @property
    def dataset_ids(self) -> tuple[str, ...]:
        return (self.dataset_id,) if isinstance(self.dataset_id, str) else self.dataset_id

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "TrainConfig":
        known = {f.name for f in fields(cls)}
        rest = {k: v for k, v in d.items() if k in known and k not in ("agap", "cql")}
        return cls(**rest, agap=AGAPConfig(**d.get("agap", {})), cql=CQLConfig(**d.get("cql", {})))
