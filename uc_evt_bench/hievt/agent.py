"""The ``hievt`` agent: the Semantic-Spatial Goal Aligner over the Adaptive Goal-Aligned Policy.

On every new instruction text the aligner turns the words into a goal box G*
(relative instructions move the goal in force; the first one starts from the
target's box in the mask); each step the AGAP policy drives towards G* from
the mask alone. It never reads ``info``.

The aligner runs synchronously by default, so one seed gives one trajectory
(the embedded backend takes ~8 ms an instruction, once per switch). With
``asynchronous=True`` it runs in the background ``GoalService`` as in the
paper's deployment: the policy keeps the previous goal until the new one is
ready, which depends on wall-clock time and so is not reproducible.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from uc_evt_bench.assets import ASSETS
from uc_evt_bench.geometry import Box, clip_bbox
from uc_evt_bench.hievt.goal import neutral_box
from uc_evt_bench.hievt.search import SearchReflexes
from uc_evt_bench.world.camera import target_box

# Since session 50 hievt's policy is the --action-scale 0.9 recipe with the last-seen plane (--memory-input
# last-seen) on the data of the teacher that backs away from a target out of the view (--expert state-pid-exit);
# sessions 21-49's files, on the paper teacher's data, are in git history (docs/agap.md, "The shipped weights").
# The search reflexes were tuned over the unscaled file and lost held-out unseen episodes over session 21's scaled
# one (13 and 8 of 180 net); over this one they win (docs/agap.md, "The search reflexes over run X4"), so
# hievt-search (since session 51) and hievt-search-progress (since session 52) run over it; hievt-search-map, whose
# map chase over it was level, keeps the unscaled file.
DEFAULT_WEIGHTS = ASSETS / "weights" / "agap_flexibleroom.pt"
NO_ACTION_SCALE_WEIGHTS = ASSETS / "weights" / "agap_flexibleroom_no_action_scale.pt"


class HIEVTAgent:
    """Instruction → goal box (aligner) → action (AGAP), from the mask and the instruction only."""

    privileged = False

    def __init__(self, weights: str | Path = DEFAULT_WEIGHTS, backend: str = "embedded", asynchronous: bool = False,
                 aligner=None, reflexes: SearchReflexes | None = None):
        from uc_evt_bench.hievt.agap.policy import load_control_policy  # torch only when an agent is made
        from uc_evt_bench.hievt.aligner import SemanticSpatialGoalAligner

        self.policy = load_control_policy(weights)
        self.aligner = aligner or SemanticSpatialGoalAligner(backend=backend)
        self.asynchronous = asynchronous
        self.reflexes = reflexes  # None: the paper's agent, AGAP acts on every step
        self.service = None
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        self.policy.reset()
        if self.reflexes is not None:
            self.reflexes.reset()
        self._instruction: str | None = None
        self._goal: Box | None = None
        if self.asynchronous:
            from uc_evt_bench.hievt.service import GoalService

            # One service for the agent's life: a fresh one per episode left the old thread calling the backend
            # while the new one did, for as long as a slow answer took (llama.cpp's is not thread-safe)
            if self.service is None:
                self.service = GoalService(self.aligner)
            else:
                self.service.reset()

    def act(self, observation) -> np.ndarray:
        mask, text = observation["mask"], observation["instruction"]
        # A switch is a new text (the agent reads no info): in the protocols consecutive texts always differ, but a
        # relative instruction drawn twice in a row (relative_share > 0) moves the env's goal twice and this once
        if text != self._instruction:
            self._instruction = text
            current = self._goal if self._goal is not None else target_box(mask)
            if self.service is not None:
                self.service.submit(text, current)
            else:
                self._adopt(self.aligner.align(text, current))
        if self.service is not None:
            self._adopt(self.service.latest())
        goal = self._goal if self._goal is not None else neutral_box()
        # Training drew goal boxes clipped to the image (uc_evt_bench.data.records), so the policy sees the same.
        action = self.policy.act(mask, clip_bbox(goal))  # every step, so the LSTM's state stays in step
        return action if self.reflexes is None else self.reflexes.act(mask, action, goal_box=goal)

    def _adopt(self, aligned) -> None:
        if aligned is not None and aligned.accepted and aligned.bbox is not None:
            self._goal = tuple(aligned.bbox)

    def close(self) -> None:
        if self.service is not None:
            self.service.close()
            self.service = None


class HIEVTNoActionScaleAgent(HIEVTAgent):
    """``hievt-no-action-scale``: ``hievt`` over AGAP trained without ``--action-scale`` (update 4 000 of the
    session-9 run; ``hievt``'s policy until session 21), the recipe the Table 3 ablations share."""

    def __init__(self, **kwargs):
        kwargs.setdefault("weights", NO_ACTION_SCALE_WEIGHTS)
        super().__init__(**kwargs)


class HIEVTExitSearchAgent(HIEVTAgent):
    """``hievt-search``: ``hievt`` plus the search reflexes (``uc_evt_bench.hievt.search``), not in the paper. Over
    ``hievt``'s policy since session 51 (``hievt-no-action-scale``'s before; paired by seed over 1 200 episodes, 116
    won and 80 lost, p = 0.012, 2.0 m/s 0.96 against 0.82 on the board: docs/agap.md, "The search reflexes over run
    X4"). ``hievt-search-map`` keeps ``hievt-no-action-scale``'s policy."""

    def __init__(self, **kwargs):
        kwargs.setdefault("reflexes", SearchReflexes())
        super().__init__(**kwargs)


class HIEVTProgressSearchAgent(HIEVTAgent):
    """``hievt-search-progress``: ``hievt-search`` whose wall slide also starts on the progress test
    (``uc_evt_bench.hievt.search.ProgressTest``; measured in docs/agap.md, session 13; on the leaderboard since
    session 14). Over ``hievt``'s policy since session 52 (``hievt-no-action-scale``'s before; paired by seed over
    1 200 episodes, 120 won and 86 lost, p = 0.021: docs/agap.md, "The search reflexes over run X4")."""

    def __init__(self, **kwargs):
        kwargs.setdefault("reflexes", SearchReflexes(progress_test=True))
        super().__init__(**kwargs)


class HIEVTMapSearchAgent(HIEVTNoActionScaleAgent):
    """``hievt-search-map``: ``hievt-search-progress``'s reflexes over ``hievt-no-action-scale``'s policy that, once
    the mask shows something on the straight walk to the target, goes round it as the planned oracle would over a
    map made from the masks (``uc_evt_bench.hievt.mapchase``; docs/agap.md, session 30). On held-out seeds it keeps
    more unseen-scene episodes (209 against 186 of 360) and fewer in FlexibleRoom (12 against 19 of 20; 2.0 m/s 9
    against 17). Since session 53 it reads a target whose feet are hidden from its box's top edge: 34 won, 10 lost
    of 260 held-out episodes paired with the chase before (unseen 100 against 86 of 180). Since session 54 the chase
    waits while the exit search turns after a target gone out of a side: 16 won, 5 lost of 260 held-out episodes
    (2.0 m/s 12 against 7 of 20)."""

    def __init__(self, **kwargs):
        kwargs.setdefault("reflexes", SearchReflexes(progress_test=True, map_chase=True))
        super().__init__(**kwargs)
