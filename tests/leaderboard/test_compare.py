"""``compare``: agents against a base, paired episode by episode (uc_evt_bench/leaderboard/compare.py)."""

import pytest

from board_support import REPO
from uc_evt_bench.jsonfile import write_json
from uc_evt_bench.leaderboard.__main__ import main
from uc_evt_bench.leaderboard.compare import ALL, UNSEEN, CompareError, compare_files, sign_test_p


def results(path, spec, outcomes, condition="switches=1", first_seed=0, env_id="UCEVT-FlexibleRoom-v0"):
    """A results file whose episode k (seed first_seed + k) reached the horizon where outcomes[k] is true."""
    episodes = [{"env_id": env_id, "env_version": 0, "condition": condition,
                 "env_kwargs": {"n_switches": 1}, "seed": first_seed + k, "max_steps": 500,
                 "length": 500 if ok else 120, "return": 400.0 if ok else 90.0} for k, ok in enumerate(outcomes)]
    write_json(path, {"agent": {"spec": spec}, "episodes": episodes})
    return path


def test_the_sign_test_is_exact():
    assert sign_test_p(0, 0) == 1.0
    assert sign_test_p(3, 0) == pytest.approx(0.25)  # 2 × (1/2)³
    assert sign_test_p(1, 3) == pytest.approx(2 * (1 + 4) / 16)  # 2 × P(at most 1 of 4) = 0.625
    assert sign_test_p(12, 3) == pytest.approx(2 * (1 + 15 + 105 + 455) / 2 ** 15)  # 0.0352
    assert sign_test_p(5, 5) == 1.0  # capped: both tails together cover everything


def test_episodes_are_paired_and_counted_both_ways(tmp_path):
    base = results(tmp_path / "a.json", "a", [True, True, False, False, True])
    other = results(tmp_path / "b.json", "b", [True, False, True, True, True])
    (c,) = compare_files([base, other])
    (row,) = c.rows  # one cell only: no pooled row
    assert (c.base, c.other, row.n, row.base_successes, row.successes) == ("a", "b", 5, 3, 4)
    assert (row.won, row.lost, row.net) == (2, 1, 1)  # seeds 2, 3 won; seed 1 lost
    assert row.noise == pytest.approx(3 ** 0.5) and row.p_value == pytest.approx(1.0)
    assert row.ar_difference == pytest.approx((310 + 310 - 310) / 5)  # returns 400 against 90 per swap


def test_files_of_one_agent_are_pooled_and_cells_add_up(tmp_path):
    files = [results(tmp_path / "a1.json", "a", [True, False]),
             results(tmp_path / "a2.json", "a", [False, False], condition="switches=2"),
             results(tmp_path / "b1.json", "b", [True, True]),
             results(tmp_path / "b2.json", "b", [True, False, True], condition="switches=2")]
    (c,) = compare_files(files)
    cells = {r.cell: (r.n, r.won, r.lost) for r in c.rows}
    assert cells == {"UCEVT-FlexibleRoom-v0[switches=1]": (2, 1, 0), "UCEVT-FlexibleRoom-v0[switches=2]": (2, 1, 0),
                     ALL: (4, 2, 0)}
    assert (c.only_base, c.only_other) == (0, 1)  # b's third switches=2 episode has no partner


def test_the_main_protocol_also_pools_the_unseen_scenes_as_the_board_ranks(tmp_path):
    files = []
    for spec, outcomes in (("a", [True, False, False]), ("b", [False, True, True])):
        for scene, ok in zip(("FlexibleRoom", "Suburb", "BrassGardens"), outcomes):
            files.append(results(tmp_path / f"{spec}_{scene}.json", spec, [ok], condition="default",
                                 env_id=f"UCEVT-{scene}-v0"))
    (c,) = compare_files(files)
    # the board's order: the training scene first, then the unseen ones as registered
    assert [r.cell for r in c.rows] == ["UCEVT-FlexibleRoom-v0", "UCEVT-BrassGardens-v0", "UCEVT-Suburb-v0", UNSEEN,
                                        ALL]
    pooled = {r.cell: (r.n, r.won, r.lost) for r in c.rows[-2:]}
    assert pooled == {UNSEEN: (2, 2, 0), ALL: (3, 2, 1)}  # FlexibleRoom, lost, is outside the unseen pool


def test_the_base_is_chosen_by_name_and_bad_input_says_what_was_expected(tmp_path):
    a = results(tmp_path / "a.json", "a", [True, False])
    b = results(tmp_path / "b.json", "b", [False, True])
    (c,) = compare_files([a, b], base="b")
    assert (c.base, c.other, c.rows[0].won, c.rows[0].lost) == ("b", "a", 1, 1)
    with pytest.raises(CompareError, match="--base 'c' is none of the files' agents: a, b"):
        compare_files([a, b], base="c")
    with pytest.raises(CompareError, match="one agent"):
        compare_files([a])
    elsewhere = results(tmp_path / "c.json", "c", [True], first_seed=100)
    with pytest.raises(CompareError, match="share no episode"):
        compare_files([a, elsewhere])
    clash = results(tmp_path / "a_again.json", "a", [False, False])  # seed 0 reached the horizon in a.json
    with pytest.raises(CompareError, match="played .* twice with different outcomes"):
        compare_files([a, clash, b])
    (tmp_path / "junk.json").write_text("{not json")
    with pytest.raises(CompareError, match="junk.json: not a results file"):
        compare_files([a, tmp_path / "junk.json"])


def test_the_cli_compares_the_boards_table3_entries(capsys):
    """The README's figures: against hievt-no-action-scale's 181 of 200 (the recipe it changes one thing of), the
    vector goal 186 (12 won, 7 lost)."""
    board = REPO / "leaderboard"
    assert main(["compare", str(board / "hievt-no-action-scale" / "switches.json.gz"),
                 str(board / "hievt-vector-goal" / "switches.json.gz")]) == 0
    out = capsys.readouterr().out
    assert out.startswith("hievt-vector-goal against hievt-no-action-scale\n")
    pooled = out.strip().splitlines()[-1].split()
    assert pooled[:8] == ["all", "200", "0.905", "0.930", "12", "7", "+5", "±4.4"]
    docs = (REPO / "docs" / "leaderboard.md").read_text()
    shown = docs.split("switches.json.gz leaderboard/hievt-vector-goal/switches.json.gz\n", 1)[1].split("```")[0]
    assert shown == out  # docs/leaderboard.md prints what the command prints
    assert main(["compare", str(board / "hievt" / "switches.json.gz")]) == 2  # bad input, as for every command
    assert "compare needs two or more" in capsys.readouterr().err


def test_two_runs_of_one_agent_compare_under_labels(tmp_path, capsys):
    before = results(tmp_path / "before.json", "a", [True, True, False])
    after = results(tmp_path / "after.json", "a", [False, True, True])
    with pytest.raises(CompareError, match=r"label two runs apart: LABEL=PATH"):
        compare_files([before, after])
    (c,) = compare_files([f"old={before}", f"new={after}"])
    assert (c.base, c.other, c.rows[0].won, c.rows[0].lost) == ("old", "new", 1, 1)
    (c,) = compare_files([f"old={before}", f"new={after}"], base="new")
    assert (c.base, c.other, c.rows[0].won, c.rows[0].lost) == ("new", "old", 1, 1)
    # a file whose own name holds "=" is read as the file it is
    odd = results(tmp_path / "x=1.json", "b", [True, True, True])
    (c,) = compare_files([before, str(odd)])
    assert (c.other, c.rows[0].won) == ("b", 1)
    assert main(["compare", f"old={before}", f"new={after}"]) == 0
    assert capsys.readouterr().out.startswith("new against old\n")
