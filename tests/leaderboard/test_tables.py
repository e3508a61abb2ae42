"""Ranking, cells and the paper's reference table, with numbers worked by hand."""

import json

import pytest

from board_support import REPO
from uc_evt_bench.leaderboard import paper as paper_tables
from uc_evt_bench.leaderboard.tables import Entry, csv_text, fmt, paper_cell, ranked, ranking_keys


def agg(ar, el, sr, n=50):
    return {"n": n, "AR": ar, "AR_ci": [ar - 10, ar + 10], "EL": el, "EL_ci": [el - 5, el + 5], "SR": sr,
            "SR_ci": [max(0.0, sr - 0.1), min(1.0, sr + 0.1)]}


def row(name, sr, ar, privileged=False, partial=()):
    return Entry(name, name, privileged, tuple(partial), {"UCEVT-Suburb-v0": agg(ar, 400, sr)}, agg(ar, 400, sr), 0.5)


def test_ranked_by_sr_then_ar_ties_share_a_rank_privileged_and_partial_never_ranked():
    rows = [row("a", 0.5, 100), row("b", 0.7, 50), row("c", 0.5, 120), row("d", 0.5, 100),
            row("oracle", 1.0, 300, privileged=True), row("short", 0.9, 200, partial=["2 episodes"])]
    order = [(rank, e.name) for rank, e in ranked(rows)]
    # b has the best SR; c beats a and d on AR at equal SR; a and d tie and share rank 3 (then by folder name).
    assert order == [(1, "b"), (2, "c"), (3, "a"), (3, "d"), (None, "oracle"), (None, "short")]


def test_main_ranks_on_the_unseen_scenes_only():
    keys = ["UCEVT-FlexibleRoom-v0", "UCEVT-Suburb-v0", "UCEVT-RoofCity-v0"]
    assert ranking_keys("main", keys) == ["UCEVT-Suburb-v0", "UCEVT-RoofCity-v0"]
    assert ranking_keys("speed", ["a[speed=0.5]", "a[speed=2.0]"]) == ["a[speed=0.5]", "a[speed=2.0]"]


def test_cells_are_the_papers_format_with_intervals():
    assert paper_cell(agg(154.4, 365.2, 0.5)) == "154/365/0.50<br><sub>SR [0.40, 0.60] AR [144, 164]</sub>"
    assert paper_cell(None) == "–"
    assert fmt(-0.2, 0) == "0" and fmt(-0.6, 0) == "-1"


def test_csv_has_a_row_per_cell_and_pooled_figure():
    lines = csv_text({"main": [row("a", 0.5, 100)]}).splitlines()
    assert lines[0].startswith("protocol,rank,ranked,submission")
    assert lines[1].startswith("main,1,True,a,a,False,False,UCEVT-Suburb-v0,UCEVT-Suburb-v0,default,50,100,90,110,")
    assert lines[2].startswith("main,1,True,a,a,False,False,unseen (pooled),,,50,100")


def test_paper_tables_hold_tables_1_to_3():
    paper = json.loads((REPO / "envs_assets" / "paper_tables.json").read_text())
    t1, t2, t3 = paper["tables"]
    assert (t1["id"], t2["id"], t3["id"]) == ("tab:main", "tab:speed_comparison", "tab:ablation")
    assert "UnrealCV" in paper["note"] and "not comparable" in paper["note"]
    ours = {r["method"]: r["cells"] for r in t1["rows"]}["Ours (HIEVT)"]
    assert dict(zip(t1["columns"], ours))["RoofCity"] == "86/400/0.58"
    assert t2["rows"][0]["cells"] == ["154/365/0.50", "-5/330/0.44", "-23/125/0.02"]
    assert t3["rows"][-1]["cells"][-1] == "274/496/0.98"
    assert all(len(r["cells"]) == len(t["columns"]) for t in paper["tables"] for r in t["rows"])


def test_the_paper_s_cell_for_an_agent_here_that_re_implements_its_row():
    paper, fr = paper_tables.load(), "UCEVT-FlexibleRoom-v0"
    assert paper_tables.cell(paper, "hievt", "UCEVT-RoofCity-v0", "default") == "86/400/0.58"  # Table 1
    assert paper_tables.cell(paper, "bbox-pid", fr, "speed=2.0") == "-23/125/0.02"  # Table 2, first row
    assert paper_tables.cell(paper, "ensembled-rl", fr, "speed=0.5") == "183/330/0.36"  # Table 2's "Ensembled Policy"
    assert paper_tables.cell(paper, "hievt", fr, "switches=4") == "274/496/0.98"  # Table 3's full method
    assert paper_tables.cell(paper, "hievt-search", fr, "default") is None  # not in the paper
    assert paper_tables.cell(paper, "hievt", "UCEVT-Suburb-v0", "speed=2.0") is None  # Table 2 is FlexibleRoom's


def test_a_board_folder_s_own_paper_tables_come_before_the_package_s(tmp_path):
    assert paper_tables.load(tmp_path) == paper_tables.load()  # none of its own: the package's
    own = {"source": "s", "note": "a fork's own", "cell_format": "AR/EL/SR", "tables": []}
    (tmp_path / "paper_tables.json").write_text(json.dumps(own))
    assert paper_tables.load(tmp_path)["note"] == "a fork's own"


def test_a_paper_tables_file_without_what_the_tables_read_is_refused_with_what_was_expected(tmp_path):
    table = {"id": "tab:main", "title": "t", "extra_column": None, "columns": ["Suburb", "RoofCity"],
             "rows": [{"method": "Ours (HIEVT)", "cells": ["1/2/0.3"]}]}  # one cell short
    (tmp_path / "paper_tables.json").write_text(json.dumps({"source": "s", "note": "n", "cell_format": "c",
                                                            "tables": [table]}))
    with pytest.raises(ValueError, match="each row of 'tab:main' with a \"method\" and one cell per column"):
        paper_tables.load(tmp_path)
    (tmp_path / "paper_tables.json").write_text(json.dumps({"tables": []}))
    with pytest.raises(ValueError, match='expected an object with "source"'):
        paper_tables.load(tmp_path)


def test_column_titles():
    from uc_evt_bench.leaderboard.tables import short

    assert [short(k) for k in ("UCEVT-Suburb-v0", "UCEVT-FlexibleRoom-v0[speed=2.0]",
                               "UCEVT-FlexibleRoom-v0[switches=1]",
                               "UCEVT-FlexibleRoom-v0[switches=3]")] == ["Suburb", "2.0 m/s", "1 switch", "3 switches"]
