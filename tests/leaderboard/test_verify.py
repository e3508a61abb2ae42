"""verify accepts a real submission and rejects each tampering with its reason and place."""

import json

import pytest

from agent_files import TURNER_FILE
from board_support import SHORT, edit, metadata
from fresh_python import last_line
from uc_evt_bench.jsonfile import read_json, write_json
from uc_evt_bench.leaderboard.__main__ import main
from uc_evt_bench.leaderboard.verify import verify
from uc_evt_bench.runner.evaluate import RunConfig, evaluate
from uc_evt_bench.runner.results import cpu_kind


def reasons(folder, **kwargs) -> str:
    report = verify(folder, **{"replays": 0, **kwargs})
    assert not report.accepted, report.summary()
    return "\n".join(map(str, report.problems))


def test_a_valid_submission_passes_with_replays(board):
    report = verify(board / "bbox-pid", replays=2, replay_seed=0)
    assert report.accepted, report.summary()
    assert report.partial  # 2 episodes of 30 steps: shown, never ranked
    assert sum("replayed episodes" in n for n in report.notes) == 2  # main.json and speed.json


def test_cli_verifies_every_folder_of_a_leaderboard(board, capsys):
    assert main(["verify", str(board), "--replay", "0"]) == 0
    assert "3 accepted, 0 rejected" in capsys.readouterr().out


def test_a_run_with_agent_kwargs_replays_with_them(tmp_path):
    (tmp_path / "turner.py").write_text(TURNER_FILE)
    folder, agent = tmp_path / "turner", f"{tmp_path / 'turner.py'}:Turner"
    folder.mkdir()
    evaluate(RunConfig(agent=agent, agent_kwargs=(("turn", 0.6),), scenes="FlexibleRoom", episodes=2, env_kwargs=SHORT,
                       executor="serial", out=folder / "main.json", progress=False))
    (folder / "submission.json").write_text(json.dumps(metadata("turner", False, {"main": "main.json"}, agent=agent)))
    report = verify(folder, replays=2, replay_seed=0)
    assert report.accepted, report.summary()
    edit(folder / "main.json", lambda d: d["agent"].pop("kwargs"))  # replayed as Turner(): turning at 0, not 0.6
    assert "episodes[0] (UCEVT-FlexibleRoom-v0 [default] seed 1000000): replay gives return" in reasons(
        folder, replays=2, replay_seed=0)

def test_an_edited_aggregate_is_rejected(board, copy_of):
    sub = copy_of(board / "bbox-pid")
    edit(sub / "main.json", lambda d: d["aggregates"]["UCEVT-FlexibleRoom-v0"].update(SR=0.99))
    assert "main.json: aggregates['UCEVT-FlexibleRoom-v0'].SR: reported 0.99, recomputed 1.0" in reasons(sub)


def test_a_dropped_episode_is_rejected_even_with_recomputed_aggregates(board, copy_of):
    sub = copy_of(board / "bbox-pid")
    edit(sub / "speed.json", lambda d: d["episodes"].pop(3), recompute=True)
    assert "speed.json: episodes: 1 of the protocol's 6 episodes are missing: UCEVT-FlexibleRoom-v0 [speed=1.0] " \
           "seed 1000001" in reasons(sub)


def test_a_duplicated_seed_is_rejected(board, copy_of):
    sub = copy_of(board / "bbox-pid")
    edit(sub / "main.json", lambda d: d["episodes"].insert(1, dict(d["episodes"][0])), recompute=True)
    assert "main.json: episodes[1]: duplicated episode: UCEVT-FlexibleRoom-v0 [default] seed 1000000 is also " \
           "episodes[0]" in reasons(sub)


def test_a_changed_return_is_rejected_by_the_aggregates(board, copy_of):
    sub = copy_of(board / "bbox-pid")
    edit(sub / "main.json", lambda d: d["episodes"][2].update({"return": d["episodes"][2]["return"] + 5.0}))
    assert "aggregates['UCEVT-ParkingLot-v0'].AR: reported" in reasons(sub)


def test_a_changed_return_with_recomputed_aggregates_is_caught_by_the_replay(board, copy_of):
    sub = copy_of(board / "bbox-pid")
    edit(sub / "main.json", lambda d: d["episodes"][2].update({"return": d["episodes"][2]["return"] + 5.0}),
         recompute=True)
    text = reasons(sub, replays=100, replay_seed=0)  # every episode
    assert "main.json: episodes[2] (UCEVT-ParkingLot-v0 [default] seed 1000000): replay gives return" in text


def _parted_on_another_cpu(board, copy_of, cpu, mkl_cbwr):
    """bbox-pid's submission with one return edited, recorded as made on ``cpu`` under ``mkl_cbwr`` (None: a
    file made without the variable, which records no ``mkl_cbwr``)."""
    def made_there(d):
        d["episodes"][2]["return"] += 5.0
        d["versions"].update(cpu=cpu, mkl_cbwr=mkl_cbwr)
        if mkl_cbwr is None:
            del d["versions"]["mkl_cbwr"]

    sub = copy_of(board / "bbox-pid")
    edit(sub / "main.json", made_there, recompute=True)
    return sub


def test_a_replay_that_parts_from_a_file_made_on_another_cpu_kind_is_a_note(board, copy_of):
    # Float rounding may part a network's trajectory from its record on another CPU kind (MKL left to choose
    # by CPU): noted, not counted.
    sub = _parted_on_another_cpu(board, copy_of, "Another CPU, avx2", None)
    report = verify(sub, replays=100, replay_seed=0)
    assert report.accepted, report.summary()
    parted = [n for n in report.notes if "not counted" in n]
    assert len(parted) == 1 and "(made on CPU Another CPU, avx2, replayed on " in parted[0]
    assert "main.json: episodes[2] (UCEVT-ParkingLot-v0 [default] seed 1000000): replay gives return" in parted[0]


def test_a_submission_that_replays_on_any_cpu_is_held_to_its_record_on_another_cpu_kind(board, copy_of):
    # The same edit as above, but the submitter says nothing in the agent rounds by CPU: a problem, not a note.
    sub = _parted_on_another_cpu(board, copy_of, "Another CPU, avx2", None)
    edit(sub / "submission.json", lambda m: m.update(replays_on_any_cpu=True))
    text = reasons(sub, replays=100, replay_seed=0)
    assert "main.json: episodes[2] (UCEVT-ParkingLot-v0 [default] seed 1000000): replay gives return" in text


def test_a_file_made_with_mkl_compatible_is_held_to_its_record_on_any_x86_cpu(board, copy_of, monkeypatch):
    # MKL's COMPATIBLE branch rounds the same on every x86 CPU, so a parted replay is a problem there
    monkeypatch.setenv("MKL_CBWR", "COMPATIBLE")
    sub = _parted_on_another_cpu(board, copy_of, "Another CPU, avx2", "COMPATIBLE")
    text = reasons(sub, replays=100, replay_seed=0)
    assert "main.json: episodes[2] (UCEVT-ParkingLot-v0 [default] seed 1000000): replay gives return" in text


def _verify_elsewhere(folder, **env) -> dict:
    """``verify(folder, replays=100, replay_seed=0)`` in a fresh interpreter under these MKL settings. MKL reads
    them once, at its first call, so this process, whose MKL already runs COMPATIBLE, cannot stand in for one
    started without it (its episodes would be refused: ``runner.mkl_branch``)."""
    code = ("import json, sys, uc_evt_bench\nfrom uc_evt_bench.leaderboard.verify import verify\n"
            "r = verify(sys.argv[1], replays=100, replay_seed=0)\n"
            "print(json.dumps({'accepted': r.accepted, 'notes': list(map(str, r.notes)), 'summary': r.summary()}))")
    return json.loads(last_line(["-c", code, str(folder)], **env))


def test_a_file_made_with_mkl_compatible_is_a_note_when_verify_runs_without_it(board, copy_of):
    report = _verify_elsewhere(_parted_on_another_cpu(board, copy_of, "Another CPU, avx2", "COMPATIBLE"),
                               MKL_CBWR="AUTO")
    assert report["accepted"], report["summary"]
    parted = [n for n in report["notes"] if "not counted" in n]
    assert len(parted) == 1 and "; made with MKL_CBWR=COMPATIBLE, replayed with AUTO, so not counted" in parted[0]


def test_mkl_compatible_counts_only_between_x86_cpus(board, copy_of, monkeypatch):
    monkeypatch.setenv("MKL_CBWR", "COMPATIBLE")  # an ARM CPU has no MKL: its kind lists no SSE/AVX level
    report = verify(_parted_on_another_cpu(board, copy_of, "Apple M2, no SIMD flags", "COMPATIBLE"), replays=100,
                    replay_seed=0)
    assert report.accepted and sum("not counted" in n for n in report.notes) == 1, report.summary()


def test_mkl_held_to_another_instruction_set_on_the_same_cpu_is_a_note(board, copy_of):
    # MKL_ENABLE_INSTRUCTIONS=AVX2 on this CPU rounds as an AVX2 CPU would: another kind in all but name
    sub = _parted_on_another_cpu(board, copy_of, cpu_kind(), "AUTO")
    report = _verify_elsewhere(sub, MKL_CBWR="AUTO", MKL_ENABLE_INSTRUCTIONS="AVX2")
    assert report["accepted"], report["summary"]
    parted = [n for n in report["notes"] if "not counted" in n]
    assert len(parted) == 1 and "; made with MKL_ENABLE_INSTRUCTIONS=(unset), replayed with AVX2, so" in parted[0]


def test_replays_on_any_cpu_must_be_true_or_false(board, copy_of):
    sub = copy_of(board / "bbox-pid")
    edit(sub / "submission.json", lambda m: m.update(replays_on_any_cpu="yes"))
    assert "submission.json.replays_on_any_cpu: has the wrong type (str)" in reasons(sub)


def test_a_replayed_schedule_that_differs_is_rejected_on_any_cpu_kind(board, copy_of):
    sub = copy_of(board / "bbox-pid")
    # the first instruction said differently: the env draws it from the seed, whatever the CPU
    edit(sub / "main.json", lambda d: (d["episodes"][0]["schedule"][0].__setitem__(1, "Keep the person on the left."),
                                       d["versions"].pop("cpu")))
    text = reasons(sub, replays=100, replay_seed=0)
    assert "main.json: episodes[0] (UCEVT-FlexibleRoom-v0 [default] seed 1000000): replay gives schedule" in text


def _agent_that_does_not_load(sub, tmp_path):
    """The submission's agent made a file whose import fails, as an agent missing a dependency here (or broken)."""
    path = tmp_path / "broken_agent.py"
    path.write_text("import a_dependency_not_installed_here\n\nclass Agent:\n    pass\n")
    edit(sub / "submission.json", lambda m: m.update(agent=f"{path}:Agent"))


def test_an_agent_that_does_not_load_is_a_note_unless_replays_are_required(board, copy_of, tmp_path):
    sub = copy_of(board / "random")
    _agent_that_does_not_load(sub, tmp_path)
    report = verify(sub, replays=2, replay_seed=0)
    assert report.accepted, report.summary()
    assert any("random/main.json: not replayed: agent" in n and "No module named 'a_dependency_not_installed_here'"
               in n for n in report.notes), report.notes
    text = reasons(sub, replays=2, replay_seed=0, require_replay=True)
    assert "random/main.json: cannot be replayed, and --require-replay holds it to a replay: agent" in text
    assert "importing" in text and "a_dependency_not_installed_here" in text


def test_an_agent_that_raises_on_replay_is_rejected_and_the_other_submissions_are_still_verified(board, copy_of,
                                                                                                  tmp_path, capsys):
    sub = copy_of(board / "random")
    path = tmp_path / "crashing_agent.py"
    path.write_text("class Agent:\n    def reset(self, seed=None):\n        self.steps = 0\n\n"
                    "    def act(self, observation):\n        self.steps += 1\n        if self.steps == 3:\n"
                    "            raise RuntimeError('step 3 is out of range\\nsecond line')\n"
                    "        return [0.0, 0.0]\n")
    edit(sub / "submission.json", lambda m: m.update(agent=f"{path}:Agent"))
    text = reasons(sub, replays=2, replay_seed=0)
    assert "random/main.json: episodes[" in text
    assert "crashing_agent.py:Agent' raised RuntimeError: step 3 is out of range (the recorded run finished the " \
           "episode)" in text and ": the replay failed: agent '" in text
    assert text.count("the replay failed") == 1  # one failure is enough: the file's other replays are not run
    assert main(["verify", str(sub), str(board / "state-pid"), "--replay", "1", "--replay-seed", "0"]) == 1
    assert "1 accepted, 1 rejected" in capsys.readouterr().out


def test_a_real_time_run_is_accepted_unreplayed_even_when_replays_are_required(board, copy_of):
    sub = copy_of(board / "random")
    edit(sub / "main.json", lambda d: d["run"].update(realtime=True))
    for required in (False, True):  # docs/leaderboard.md: --realtime results are accepted but cannot be replayed
        report = verify(sub, replays=2, replay_seed=0, require_replay=required)
        assert report.accepted, report.summary()
        assert any("random/main.json: not replayed: measured real-time latency does not reproduce" in n
                   for n in report.notes)


def test_cli_require_replay_rejects_what_it_cannot_replay_and_needs_episodes_to_replay(board, copy_of, tmp_path,
                                                                                       capsys):
    sub = copy_of(board / "random")
    assert main(["verify", str(sub), "--replay", "1", "--replay-seed", "0", "--require-replay"]) == 0
    _agent_that_does_not_load(sub, tmp_path)
    assert main(["verify", str(sub), "--replay", "1", "--replay-seed", "0"]) == 0
    assert main(["verify", str(sub), "--replay", "1", "--replay-seed", "0", "--require-replay"]) == 1
    assert "0 accepted, 1 rejected" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exit_:
        main(["verify", str(sub), "--replay", "0", "--require-replay"])
    assert exit_.value.code == 2
    assert "--require-replay needs episodes to replay: give --replay N with N >= 1, not 0" in capsys.readouterr().err
    with pytest.raises(ValueError, match="require_replay needs episodes to replay: replays must be >= 1, got 0"):
        verify(sub, replays=0, require_replay=True)


def test_a_wrong_schema_version_is_rejected(board, copy_of):
    sub = copy_of(board / "bbox-pid")
    edit(sub / "speed.json", lambda d: d.update(schema_version=2))
    assert "speed.json: schema_version: is 2; this verifier reads schema_version 1" in reasons(sub)


def test_a_partial_run_does_not_pass_as_a_full_protocol_run(board, copy_of):
    sub = copy_of(board / "bbox-pid")
    edit(sub / "submission.json", lambda m: m.update(partial=False))
    assert "main.json: is not a full 'main' protocol run (2 episodes per condition, not 50; 2 of the protocol's " \
           "10 scenes; env arguments {'max_steps': 30})" in reasons(sub)


def test_other_seeds_are_rejected(board, copy_of):
    sub = copy_of(board / "random")
    edit(sub / "main.json", lambda d: [r.update(seed=r["seed"] + 7) for r in d["episodes"]], recompute=True)
    text = reasons(sub)
    assert "episodes[0]: UCEVT-FlexibleRoom-v0 [default] seed 1000007 is not an episode of this run" in text
    assert "4 of the protocol's 4 episodes are missing" in text


def test_metadata_that_disagrees_with_the_results_is_rejected(board, copy_of):
    sub = copy_of(board / "state-pid")
    edit(sub / "submission.json", lambda m: m.update(privileged=False, package_version="9.9"))
    text = reasons(sub)
    assert "speed.json: agent.privileged: is True, submission.json says False" in text
    assert "speed.json: versions.uc-evt-bench: is '0.1.0', submission.json says '9.9'" in text


@pytest.mark.parametrize("change, reason", [
    (lambda m: m.pop("authors"), "missing field 'authors'"),
    (lambda m: m.update(results={"main": "../main.json"}), "results.main: must be a file name in the folder"),
    (lambda m: m.update(results={"chase": "main.json"}), "results.chase: unknown protocol"),
    (lambda m: m.update(metadata_version=3), "metadata_version: is 3; this verifier knows version 1"),
    (lambda m: m.update(seed=3), "submission.json: unknown fields ['seed']; known: ["),
    (lambda m: m.update(authors=[]), "submission.json.authors: must be a non-empty list of names"),
    (lambda m: m.update(authors="Test Author"), "submission.json.authors: has the wrong type (str)"),
    (lambda m: m.update(results={}), "submission.json.results: names no results file"),
    (lambda m: m.update(traces="../traces.json"), "submission.json.traces: must be a file name in the folder, got "
                                                  "'../traces.json'"),
])
def test_bad_metadata_is_rejected(board, copy_of, change, reason):
    sub = copy_of(board / "random")
    edit(sub / "submission.json", change)
    assert reason in reasons(sub)


def test_metadata_that_is_no_object_is_rejected(board, copy_of):
    sub = copy_of(board / "random")
    (sub / "submission.json").write_text("[1, 2]")
    assert "submission.json: expected a JSON object" in reasons(sub)


SHAPE, RUN = False, True  # RUN: the aggregates recomputed after the change, as a careful cheat would


@pytest.mark.parametrize("recompute, change, reason", [
    (SHAPE, lambda d: d.pop("aggregates"), "main.json: missing key 'aggregates'"),
    (SHAPE, lambda d: d.update(complete="yes"), 'main.json.complete: expected bool, found "yes"'),
    (SHAPE, lambda d: d["agent"].update(ranked=1), "main.json: agent.ranked: expected bool, found 1"),
    (SHAPE, lambda d: d["run"].pop("seed"), "main.json: run: missing key 'seed'"),
    (SHAPE, lambda d: d["episodes"][0].update(seed=True), "main.json: episodes[0].seed: expected int, found true"),
    (SHAPE, lambda d: d["episodes"][1].update(length=0),
     "main.json: episodes[1] (UCEVT-FlexibleRoom-v0 [default] seed 1000001): length 0 is outside 1..max_steps (30)"),
    (SHAPE, lambda d: d["episodes"][0].update(end_reason="bored"),
     "end_reason 'bored' is not one of ('lost', 'collision', 'max_steps')"),
    (SHAPE, lambda d: d["episodes"][0].update(schedule=[[3, "Keep the person on the left.", 350, -20]]),
     "schedule must be [[step, instruction, rho*, theta*], ...] starting at step 0"),
    (SHAPE, lambda d: d["episodes"][0]["schedule"].pop(), "schedule has 3 switches, the condition has 4"),
    (RUN, lambda d: d["run"].update(protocol="speed"),
     "main.json: run.protocol: is 'speed' but submission.json lists the file under 'main'"),
    (RUN, lambda d: d["run"].update(seed=7000000),
     "main.json: run.seed: is 7000000; leaderboard runs use the default seed 1000000"),
    (RUN, lambda d: d["run"].update(scenes=[]), "main.json: run.scenes: must list the env ids run, got []"),
    (RUN, lambda d: d["run"].update(scenes=["UCEVT-Atlantis-v0"]),
     "main.json: run: does not define a run of the 'main' protocol: unknown scene 'UCEVT-Atlantis-v0'"),
    (RUN, lambda d: d["episodes"][0].update(index=1), "main.json: episodes[0].index: is 1, the protocol gives 0"),
    (RUN, lambda d: d["episodes"][0].update(env_version="v9"),
     "main.json: episodes[0].env_version: is 'v9', the protocol gives"),
    (RUN, lambda d: d.update(n_expected=5), "main.json: complete/n_expected: say True/5, the protocol has 4 episodes"),
    (RUN, lambda d: d["agent"].update(ranked=False),
     "main.json: agent.ranked: a privileged agent is never ranked, any other one is"),
])
def test_a_results_file_of_the_wrong_shape_or_run_is_rejected_saying_where_and_what(board, copy_of, recompute,
                                                                                   change, reason):
    sub = copy_of(board / "random")
    edit(sub / "main.json", change, recompute=recompute)
    assert reason in reasons(sub)


def test_a_trace_of_another_episode_is_rejected(board, copy_of):
    sub = copy_of(board / "bbox-pid")
    edit(sub / "traces.json", lambda t: t["episodes"][0].update({"return": 1.0}))
    assert "traces.json: episodes[0]: the trace has length 30 and return 1.0" in reasons(sub)


def test_an_unreadable_file_and_a_missing_folder_file_are_named(board, copy_of, tmp_path):
    sub = copy_of(board / "random")
    (sub / "main.json").write_text("{not json")
    assert "random/main.json: not readable JSON" in reasons(sub)
    (tmp_path / "empty").mkdir()
    assert "empty/submission.json: file not found" in reasons(tmp_path / "empty")


def test_metadata_helper_matches_the_documented_fields():
    from uc_evt_bench.leaderboard.schema import METADATA_FIELDS

    assert set(metadata("x", False, {})) == set(METADATA_FIELDS) - {"traces", "notes", "replays_on_any_cpu"}
    json.dumps(metadata("x", False, {}))


def test_end_reasons_must_fit_the_length_but_a_loss_may_end_the_last_step(board, copy_of):
    from uc_evt_bench.leaderboard.schema import _check_record

    record = json.loads((board / "bbox-pid" / "main.json").read_text())["episodes"][0]
    horizon = record["max_steps"]
    assert _check_record({**record, "length": horizon, "end_reason": "max_steps"}, "r") == []
    assert _check_record({**record, "length": horizon, "end_reason": "lost"}, "r") == []  # lost on step 500
    assert _check_record({**record, "length": horizon - 1, "end_reason": "collision"}, "r") == []
    problems = _check_record({**record, "length": horizon - 1, "end_reason": "max_steps"}, "r")
    assert [p.what for p in problems] == [f"end_reason 'max_steps' does not fit length {horizon - 1} of {horizon}"]


def gzip_results(sub, protocol: str = "main"):
    """Store one of a submission's results files gzip-compressed, as the repository's own entries are."""
    doc = json.loads((sub / f"{protocol}.json").read_text())
    (sub / f"{protocol}.json").unlink()
    write_json(sub / f"{protocol}.json.gz", doc, indent=1)
    edit(sub / "submission.json", lambda m: m["results"].update({protocol: f"{protocol}.json.gz"}))


def test_a_gzip_compressed_results_file_is_verified_and_replayed_like_a_plain_one(board, copy_of):
    sub = copy_of(board / "bbox-pid")
    gzip_results(sub)
    report = verify(sub, replays=2, replay_seed=0)
    assert report.accepted, report.summary()
    assert any("main.json.gz: replayed episodes" in n for n in report.notes)
    edit_gz = sub / "main.json.gz"
    doc = read_json(edit_gz)
    doc["aggregates"]["UCEVT-FlexibleRoom-v0"]["SR"] = 0.99
    write_json(edit_gz, doc)
    assert "main.json.gz: aggregates['UCEVT-FlexibleRoom-v0'].SR: reported 0.99, recomputed 1.0" in reasons(sub)


def test_a_truncated_gzip_results_file_is_rejected_as_unreadable(board, copy_of):
    sub = copy_of(board / "bbox-pid")
    gzip_results(sub)
    raw = (sub / "main.json.gz").read_bytes()
    (sub / "main.json.gz").write_bytes(raw[: len(raw) // 2])
    assert "main.json.gz: not readable JSON" in reasons(sub)


def test_an_aggregate_without_episodes_is_rejected(board, copy_of):
    sub = copy_of(board / "random")
    edit(sub / "main.json", lambda d: d["aggregates"].update({"UCEVT-Suburb-v0": {"n": 2}}))
    assert "main.json: aggregates['UCEVT-Suburb-v0']: has no episodes in the records" in reasons(sub)
