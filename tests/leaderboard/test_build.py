"""build: deterministic tables, plots that exist, refusal on a rejected submission, the committed board rebuilds."""

import shutil

import pytest
from PIL import Image

from board_support import REPO, edit
from uc_evt_bench.leaderboard import plots
from uc_evt_bench.leaderboard.__main__ import main
from uc_evt_bench.leaderboard.build import CSV, PLOTS, README, BuildRefused, build
from uc_evt_bench.leaderboard.verify import submission_folders

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_the_build_is_deterministic_and_the_plots_are_non_empty(board, tmp_path):
    first, second = tmp_path / "a", tmp_path / "b"
    for folder in (first, second):
        shutil.copytree(board, folder)
        built = build(folder)
    for name in (README, CSV):
        assert (first / name).read_bytes() == (second / name).read_bytes()
    # the same axes with nothing to draw (this board has no traces files, so its goal-switch plot is that)
    empty = {PLOTS["sr_per_scene"]: plots.sr_per_scene, PLOTS["sr_vs_speed"]: plots.sr_vs_speed,
             PLOTS["goal_switch"]: plots.goal_switch}
    for png in built.plots:
        data = png.read_bytes()
        empty[png.name]([], tmp_path / png.name)
        assert data.startswith(PNG_SIGNATURE)
        assert (data == (tmp_path / png.name).read_bytes()) == (png.name == PLOTS["goal_switch"]), png.name
        assert data == (first / png.relative_to(second)).read_bytes()  # the same bytes from the same inputs
        with Image.open(png) as image:
            assert image.mode == "P" and len(image.getcolors(256)) > 8  # a palette, and a figure's colours on it
            if png.name == PLOTS["sr_per_scene"]:  # flat bars: at most 32 colours, a smaller file in the history
                assert len(image.getcolors(256)) <= 32
    readme = (first / README).read_text()
    # Privileged and partial rows are listed apart, link their folders, and show intervals.
    assert "[state-pid](state-pid/) | privileged (reads ground truth); partial: 2 episodes per condition" in readme
    assert "[bbox-pid](bbox-pid/)" in readme and "<sub>SR [" in readme
    assert "## Reference: the paper's figures (UnrealCV, not comparable row for row)" in readme
    assert "| Ours (HIEVT) | 50 | 278/500/1.0 |" in readme
    assert [f"![{t}]({p})" for t, p in (("SR per scene", PLOTS["sr_per_scene"]),)][0] in readme


def test_the_cli_builds_and_refuses_a_rejected_submission(board, tmp_path, capsys):
    folder = tmp_path / "leaderboard"
    shutil.copytree(board, folder)
    assert main(["build", str(folder)]) == 0
    edit(folder / "random" / "main.json", lambda d: d["aggregates"]["UCEVT-ParkingLot-v0"].update(AR=1e3))
    with pytest.raises(BuildRefused, match=r"random/main.json: aggregates\['UCEVT-ParkingLot-v0'\].AR"):
        build(folder)
    assert main(["build", str(folder)]) == 1


def test_the_committed_leaderboard_rebuilds_byte_for_byte(tmp_path):
    committed = REPO / "leaderboard"
    if not submission_folders(committed):
        pytest.skip("no submissions committed yet")
    copy = tmp_path / "leaderboard"
    shutil.copytree(committed, copy)
    for name in (README, CSV):
        (copy / name).unlink()
    build(copy)
    for name in (README, CSV):
        assert (copy / name).read_bytes() == (committed / name).read_bytes(), f"leaderboard/{name} is stale: rebuild it"


def test_the_cli_names_a_missing_board_folder_and_a_negative_replay_count(tmp_path, capsys):
    assert main(["build", str(tmp_path / "nowhere")]) == 2
    assert f"error: {tmp_path / 'nowhere'} is not a folder: build takes the leaderboard's folder" in \
        capsys.readouterr().err
    with pytest.raises(SystemExit) as stop:
        main(["verify", str(tmp_path), "--replay", "-1"])
    assert stop.value.code == 2 and "--replay must be episodes >= 0 per results file" in capsys.readouterr().err
    assert main(["verify", str(tmp_path)]) == 2  # an empty folder: bad input, not a rejected submission
    assert f"error: no submission folder (one with a submission.json) in {tmp_path}" in capsys.readouterr().err
