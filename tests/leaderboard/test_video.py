"""The recorder: a short episode as MP4 and GIF, read back; its replay is the runner's episode."""

import cv2
import pytest
from PIL import Image

from board_support import SHORT
from uc_evt_bench.runner.evaluate import RunConfig, evaluate
from uc_evt_bench.runner.results import deterministic_view
from uc_evt_bench.video import main


def test_a_short_video_is_written_and_reads_back_with_opencv(tmp_path, capsys):
    out = tmp_path / "videos"
    results = tmp_path / "res.json"
    evaluate(RunConfig(agent="bbox-pid", scenes="FlexibleRoom", episodes=1, env_kwargs=(("max_steps", 20),),
                       executor="serial", out=results, progress=False))
    code = main(["--agent", "bbox-pid", "--episodes", "0", "--env-kwargs", '{"max_steps": 20}', "--out", str(out),
                 "--gif", "--gif-steps", "5:14", "--results", str(results), "--trace", str(tmp_path / "t.json")])
    assert code == 0, capsys.readouterr().err
    assert "(matches the results file)" in capsys.readouterr().err
    video = cv2.VideoCapture(str(out / "UCEVT-FlexibleRoom-v0_default_seed1000000.mp4"))
    frames = []
    while True:
        ok, frame = video.read()
        if not ok:
            break
        frames.append(frame)
    assert len(frames) == 21  # the reset and 20 steps, one frame each
    assert frames[0].shape == (296, 768, 3)  # RGB | mask with goal box | map, over a caption
    gif = Image.open(out / "UCEVT-FlexibleRoom-v0_default_seed1000000.gif")
    assert gif.n_frames == 10 and gif.size == (384, 148)


def test_recording_does_not_change_the_episode(tmp_path):
    """The record played through the recorder (rendering every step) equals the runner's."""
    from uc_evt_bench.runner.loading import build, resolve
    from uc_evt_bench.runner.protocols import make_jobs
    from uc_evt_bench.video import record_episode

    doc = evaluate(RunConfig(agent="random", protocol="speed", episodes=1, env_kwargs=SHORT, executor="serial",
                             out=tmp_path / "r.json", progress=False))
    spec = resolve("random")
    for job, stored in zip(make_jobs("speed", episodes=1, env_kwargs=SHORT), doc["episodes"]):
        frames = []
        record, trace = record_episode(build(spec), "random", job, "speed", [lambda step, f: frames.append(step)])
        assert deterministic_view({"episodes": [record]}) == deterministic_view({"episodes": [stored]})
        assert frames == list(range(record["length"] + 1)) and len(trace["target_box"]) == record["length"] + 1


@pytest.mark.parametrize("argv, message", [
    (["--episodes", "3-1"], "error: --episodes must be indices >= 0 and ranges FIRST-LAST, e.g. '0,3,5-7'; got '3-1'"),
    (["--gif", "--gif-steps", "5"], "error: --gif-steps must be FIRST:LAST with 0 <= FIRST <= LAST"),
    (["--condition", "speed=9"], "error: no episode matches --condition 'speed=9'"),
    (["--env-kwargs", '{"max_stepz": 1}'], 'error: --env-kwargs {"max_stepz": 1} on UCEVT-FlexibleRoom-v0: the env '
                                           "takes no argument 'max_stepz'"),
    (["--results", "missing.json"], "error: --results missing.json: not a results file of python -m uc_evt_bench.run"),
    (["--latency", "-2"], "error: --latency must be a non-negative number of seconds, got -2.0"),
])
def test_bad_arguments_exit_2_before_any_video(tmp_path, capsys, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    assert main(["--agent", "bbox-pid", "--out", str(tmp_path / "videos"), *argv]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "videos").exists()


def test_a_file_as_out_exits_2_before_any_video(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("a file, not the videos' folder\n")
    assert main(["--agent", "bbox-pid", "--episodes", "0", "--out", str(tmp_path / "notes.txt")]) == 2
    assert capsys.readouterr().err == (f"error: --out {tmp_path / 'notes.txt'} is a file; expected a folder for the "
                                       "videos (made if missing)\n")
    assert (tmp_path / "notes.txt").read_text() == "a file, not the videos' folder\n"


def test_the_trace_names_the_agent_kwargs_only_when_given(tmp_path, capsys):
    from agent_files import TURNER_FILE
    from uc_evt_bench.jsonfile import read_json

    (tmp_path / "turner.py").write_text(TURNER_FILE)
    common = ["--agent", f"{tmp_path / 'turner.py'}:Turner", "--episodes", "0", "--env-kwargs", '{"max_steps": 5}',
              "--no-mp4"]
    assert main([*common, "--agent-kwargs", '{"turn": 0.25}', "--trace", str(tmp_path / "k.json")]) == 0
    assert main([*common, "--trace", str(tmp_path / "plain.json")]) == 0
    with_kwargs, plain = read_json(tmp_path / "k.json"), read_json(tmp_path / "plain.json")
    assert with_kwargs["agent_kwargs"] == {"turn": 0.25} and "agent_kwargs" not in plain
    assert with_kwargs["agent"] == plain["agent"]
