"""The run's closing table: this run's cells, and the paper's beside them for an agent whose row it has."""

from uc_evt_bench.leaderboard import paper
from uc_evt_bench.runner.table import format_table, markdown_table


def _agg(env_id, condition, ar, el, sr):
    return {"env_id": env_id, "condition": condition, "n": 2, "AR": ar, "AR_ci": [ar - 1, ar + 1], "EL": el,
            "EL_ci": [el, el], "SR": sr, "SR_ci": [sr, sr]}


def _doc(spec):
    aggs = {"UCEVT-FlexibleRoom-v0[speed=2.0]": _agg("UCEVT-FlexibleRoom-v0", "speed=2.0", 255.4, 428.6, 0.7),
            "UCEVT-Suburb-v0[speed=2.0]": _agg("UCEVT-Suburb-v0", "speed=2.0", 100.0, 200.0, 0.5)}
    return {"agent": {"spec": spec, "name": "X", "privileged": False}, "aggregates": aggs, "complete": True,
            "episodes": [], "n_expected": 4}


def test_the_paper_s_cell_stands_beside_the_run_s_where_it_has_one():
    lines = format_table(_doc("hievt"), paper.load()).splitlines()
    assert lines[1].split()[-2:] == ["paper", "(UnrealCV)"]
    assert lines[3].split()[-2:] == ["255/429/0.70", "145/463/0.84"]  # Table 2, HIEVT at 2.0 m/s
    assert lines[4].split()[-2:] == ["100/200/0.50", "–"]  # the paper ran no speed test in Suburb
    assert lines[-1].startswith("paper (UnrealCV): the paper's own figure")


def test_no_paper_column_for_an_agent_the_paper_has_no_row_for():
    table = format_table(_doc("hievt-search"), paper.load())
    assert "UnrealCV" not in table and table.splitlines()[3].split()[-1] == "255/429/0.70"
    assert "UnrealCV" not in format_table(_doc("hievt"))  # no tables given


def test_the_markdown_table_has_a_row_per_file_and_leaves_a_cell_it_lacks_empty():
    one = _doc("hievt")
    other = {**_doc("bbox-pid"), "agent": {"spec": "bbox-pid", "name": "B", "privileged": True}}
    del other["aggregates"]["UCEVT-Suburb-v0[speed=2.0]"]
    assert markdown_table([one, other]).splitlines() == [
        "| agent | FlexibleRoom[speed=2.0] | Suburb[speed=2.0] |", "|---|---|---|",
        "| hievt | 255/429/0.70 | 100/200/0.50 |", "| bbox-pid (privileged) | 255/429/0.70 |  |"]


def test_the_table_command_prints_files_and_names_one_that_is_no_results_file(tmp_path, capsys):
    import gzip
    import json

    from uc_evt_bench.runner.table import main

    good, bad = tmp_path / "hievt.json", tmp_path / "notes.json"
    good.write_text(json.dumps(_doc("hievt")))
    bad.write_text(json.dumps({"episodes": []}))
    assert main([str(good)]) == 0
    assert "| hievt | 255/429/0.70 | 100/200/0.50 |" in capsys.readouterr().out
    assert main([str(good), str(bad)]) == 2
    assert f"error: {bad}: not a results file of python -m uc_evt_bench.run (no 'agent', 'aggregates')" in \
        capsys.readouterr().err
    cut = tmp_path / "cut.json.gz"  # a truncated gzip file reads as EOFError, not OSError
    cut.write_bytes(gzip.compress(good.read_bytes())[:40])
    assert main([str(cut)]) == 2
    assert f"error: {cut}: not a results file of python -m uc_evt_bench.run (" in capsys.readouterr().err
