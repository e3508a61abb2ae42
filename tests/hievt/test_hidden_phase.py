"""scripts/hidden_phase.py, session 47's interventions on the steps without the target, on real FlexibleRoom masks."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from room_masks import flexible_room_masks
from uc_evt_bench.hievt.agent import DEFAULT_WEIGHTS, NO_ACTION_SCALE_WEIGHTS, HIEVTAgent

_SPEC = importlib.util.spec_from_file_location("hidden_phase",
                                               Path(__file__).parents[2] / "scripts" / "hidden_phase.py")
hidden_phase = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(hidden_phase)

FAR = "Stay far behind the person, about 6 meters away"  # a goal beyond the target: the shipped file backs


def _observations(text=FAR, seen=6, hidden=8):
    """``seen`` real masks with the target, then the last of them with its target pixels erased ``hidden`` times."""
    masks = flexible_room_masks(seen)
    gone = np.where(np.all(masks[-1] == 255, axis=-1)[..., None], 0, masks[-1]).astype(np.uint8)
    return [{"mask": m, "instruction": text} for m in masks + [gone] * hidden]


def test_no_backing_once_hidden_for_longer_than_allowed(aligner):
    observations = _observations()
    plain = HIEVTAgent(aligner=aligner)
    capped = hidden_phase.NoBackingWhileHidden(weights=DEFAULT_WEIGHTS, after_hidden_steps=2, aligner=aligner)
    plain.reset()
    capped.reset()
    for k, obs in enumerate(observations):
        a, b = plain.act(obs).tolist(), capped.act(obs).tolist()
        assert a[0] == -1.0  # the plain agent backs at full speed on every step, seen or not
        # steps 0-5 show the target, 6 and 7 are its first two hidden steps: as the plain agent; then no backing
        assert b == (a if k < 8 else [0.0, a[1]])


def test_split_by_target_takes_each_file_s_action_on_its_steps(aligner):
    observations = _observations(hidden=4)
    seen_file, hidden_file = (HIEVTAgent(weights=w, aligner=aligner)
                              for w in (DEFAULT_WEIGHTS, NO_ACTION_SCALE_WEIGHTS))
    split = hidden_phase.SplitByTarget(seen_weights=DEFAULT_WEIGHTS, hidden_weights=NO_ACTION_SCALE_WEIGHTS,
                                       aligner=aligner)
    for agent in (seen_file, hidden_file, split):
        agent.reset()
    differ = 0
    for k, obs in enumerate(observations):
        a, b, c = seen_file.act(obs).tolist(), hidden_file.act(obs).tolist(), split.act(obs).tolist()
        assert c == (a if k < 6 else b)
        differ += a != b
    assert differ == len(observations)  # the two files never agree here, so each step tells which one acted


def test_a_negative_allowance_is_refused(aligner):
    with pytest.raises(ValueError, match="after_hidden_steps must be >= 0"):
        hidden_phase.NoBackingWhileHidden(after_hidden_steps=-1, aligner=aligner)
