"""Refusals: one line on stderr and status 2; a file where a folder is expected is refused by name."""

import pytest

from uc_evt_bench.refusals import EXIT_REFUSED, Refused, exit_refused, refuse_a_file_for_a_folder, report_refused


def test_a_refusal_is_one_line_on_stderr_and_status_2(capsys):
    assert report_refused(Refused("--episodes must be a positive integer, got 0")) == EXIT_REFUSED == 2
    assert capsys.readouterr().err == "error: --episodes must be a positive integer, got 0\n"
    with pytest.raises(SystemExit) as stop:
        exit_refused(Refused("no dataset x/y-v0"))
    assert stop.value.code == 2 and stop.value.__suppress_context__  # "from None": no chained traceback
    assert capsys.readouterr().err == "error: no dataset x/y-v0\n"


def test_a_file_where_a_folder_is_expected_is_refused_a_folder_or_nothing_is_not(tmp_path):
    (tmp_path / "notes.txt").write_text("a file\n")
    with pytest.raises(Refused, match=r"^--out .*notes.txt is a file; expected a folder for the videos \(made if "
                                      r"missing\)$"):
        refuse_a_file_for_a_folder(tmp_path / "notes.txt", "a folder for the videos", f"--out {tmp_path / 'notes.txt'}")
    with pytest.raises(Refused, match=r"notes.txt is a file; expected the folder that holds the datasets"):
        refuse_a_file_for_a_folder(str(tmp_path / "notes.txt"), "the folder that holds the datasets")
    refuse_a_file_for_a_folder(tmp_path, "a folder")  # a folder: fine
    refuse_a_file_for_a_folder(tmp_path / "not yet", "a folder")  # missing: made later, fine
    assert not (tmp_path / "not yet").exists()
