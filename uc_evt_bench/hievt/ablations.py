"""Table 3's ablations of HIEVT, each the full agent over differently trained AGAP weights.

- ``hievt-vector-goal``: the goal box enters the aligner as its four numbers beside the CNN features, not as
  an image plane (``--goal-input vector``);
- ``hievt-no-reward-regression``: no auxiliary reward head loss (``--aux-weight 0``);
- ``hievt-polar-reward``: trained on the env's rho/theta reward instead of the IoU reward (``--reward polar``).

Each is ``hievt-no-action-scale``'s recipe (``hievt``'s until session 21) with that one change: the same
dataset (``noisy-pid-speeds-v0``, the target at 0.5–2.0 m/s), seed, batch size, learning rate and random shift
(``--shift-px 4``), 4,000 updates, stored as float16 (``uc_evt_bench.hievt.agap.compact``), and the same
aligner. So each compares with the ``hievt-no-action-scale`` row (README, "Table 3"; docs/agap.md has the
commands); ``hievt`` itself adds ``--action-scale 0.9`` to that recipe. Until session 15 they were
2,000-update runs without the shift, compared with a reference of that recipe that was never shipped.
"""

from __future__ import annotations

from uc_evt_bench.assets import ASSETS
from uc_evt_bench.hievt.agent import HIEVTAgent

WEIGHTS = ASSETS / "weights"


class HIEVTVectorGoal(HIEVTAgent):
    def __init__(self, **kwargs):
        super().__init__(weights=WEIGHTS / "agap_flexibleroom_vector_goal.pt", **kwargs)


class HIEVTNoRewardRegression(HIEVTAgent):
    def __init__(self, **kwargs):
        super().__init__(weights=WEIGHTS / "agap_flexibleroom_no_reward_regression.pt", **kwargs)


class HIEVTPolarReward(HIEVTAgent):
    def __init__(self, **kwargs):
        super().__init__(weights=WEIGHTS / "agap_flexibleroom_polar_reward.pt", **kwargs)
