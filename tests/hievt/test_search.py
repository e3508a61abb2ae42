"""The exit-search reflex of ``hievt-search``: it acts only after the target left through a side of the image."""

import numpy as np
import pytest

from uc_evt_bench.hievt.search import ExitSearch

EMPTY = np.zeros((64, 64, 3), np.uint8)


def _mask(col0: int, col1: int) -> np.ndarray:
    """A target (white) occupying columns col0..col1-1 of a 64 × 64 mask, rows 20..40."""
    mask = EMPTY.copy()
    mask[20:40, col0:col1] = 255
    return mask


def test_a_target_that_left_on_the_right_is_searched_for_by_backing_then_turning_right():
    search = ExitSearch(edge=0.15, back_steps=2)
    assert search.action(_mask(56, 62)) is None  # right edge at 62/64 = 0.97 > 0.85: seen, AGAP acts
    np.testing.assert_array_equal(search.action(EMPTY), [-1.0, 1.0])  # backing away while it turns ...
    np.testing.assert_array_equal(search.action(EMPTY), [-1.0, 1.0])
    np.testing.assert_array_equal(search.action(EMPTY), [0.0, 1.0])  # ... for back_steps, then on the spot
    np.testing.assert_array_equal(search.action(EMPTY), [0.0, 1.0])  # until it is back
    assert search.action(_mask(40, 46)) is None


def test_the_default_search_backs_for_one_and_a_half_seconds_and_each_new_exit_backs_again():
    search = ExitSearch()
    search.action(_mask(58, 64))
    actions = [search.action(EMPTY) for _ in range(17)]
    assert [a[0] for a in actions] == [-1.0] * 15 + [0.0] * 2  # 15 steps of 0.1 s
    search.action(_mask(60, 64))  # a sliver at the edge again: a new exit
    np.testing.assert_array_equal(search.action(EMPTY), [-1.0, 1.0])
    search.action(_mask(28, 36))  # mid-image: no exit, nothing to back from
    assert search.action(EMPTY) is None


def test_with_no_backing_it_turns_on_the_spot():
    search = ExitSearch(back_steps=0)
    search.action(_mask(2, 8))  # left edge at 2/64 = 0.03 < 0.15
    np.testing.assert_array_equal(search.action(EMPTY), [0.0, -1.0])


def test_a_target_that_left_on_the_left_turns_left():
    search = ExitSearch(edge=0.15)
    search.action(_mask(2, 8))  # left edge at 2/64 = 0.03 < 0.15
    np.testing.assert_array_equal(search.action(EMPTY), [-1.0, -1.0])


def test_a_target_hidden_mid_image_is_left_to_agap():
    search = ExitSearch(edge=0.15)
    search.action(_mask(28, 36))  # 0.44 .. 0.56: well inside the view
    assert search.action(EMPTY) is None
    search.action(_mask(10, 20))  # left edge 10/64 = 0.156, just inside the 0.15 band's limit
    assert search.action(EMPTY) is None


def test_reset_forgets_the_last_exit():
    search = ExitSearch()
    search.action(_mask(58, 64))
    search.reset()
    assert search.action(EMPTY) is None


@pytest.mark.parametrize("edge", [0.0, 0.5, -0.1])
def test_edge_must_be_a_fraction_of_the_half_width(edge):
    with pytest.raises(ValueError, match=r"edge must be a fraction"):
        ExitSearch(edge=edge)


@pytest.mark.parametrize("steps", [-1, 2.5, True])
def test_back_steps_must_be_a_whole_number_of_steps(steps):
    with pytest.raises(ValueError, match=r"back_steps must be a whole number"):
        ExitSearch(back_steps=steps)


def test_hievt_search_overrides_agap_only_after_an_exit(aligner):
    pytest.importorskip("torch")
    from uc_evt_bench.hievt.agent import HIEVTAgent, HIEVTExitSearchAgent
    from uc_evt_bench.runner.loading import resolve

    assert resolve("hievt-search").target == "uc_evt_bench.hievt.agent:HIEVTExitSearchAgent"
    text = "Keep the person in the far-away center."
    steps = [_mask(56, 62), EMPTY, EMPTY]  # its AGAP: hievt's policy (uc_evt_bench.hievt.agent)
    plain, searching = HIEVTAgent(aligner=aligner), HIEVTExitSearchAgent(aligner=aligner)
    a = [plain.act({"mask": m, "instruction": text}) for m in steps]
    b = [searching.act({"mask": m, "instruction": text}) for m in steps]
    np.testing.assert_array_equal(a[0], b[0])  # seen: the same AGAP action
    for k in (1, 2):
        np.testing.assert_array_equal(b[k], [-1.0, 1.0])  # backing away as it turns right
        assert not np.array_equal(a[k], b[k])


def test_hievt_search_progress_is_hievt_search_with_the_progress_test(aligner):
    pytest.importorskip("torch")
    from uc_evt_bench.hievt.agent import HIEVTExitSearchAgent, HIEVTProgressSearchAgent
    from uc_evt_bench.hievt.search import ProgressTest
    from uc_evt_bench.runner.loading import resolve

    assert resolve("hievt-search-progress").target == "uc_evt_bench.hievt.agent:HIEVTProgressSearchAgent"
    assert isinstance(HIEVTProgressSearchAgent(aligner=aligner).reflexes.wall_slide.progress_test, ProgressTest)
    assert HIEVTExitSearchAgent(aligner=aligner).reflexes.wall_slide.progress_test is None
