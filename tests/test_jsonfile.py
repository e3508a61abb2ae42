"""JSON files gzip-compressed by name: the same document back, reproducible bytes, plain files left plain."""

import gzip
import json

import pytest

from uc_evt_bench.jsonfile import READ_ERRORS, encode_json, read_json, write_json

DOC = {"episodes": [{"seed": 1000000, "return": 412.625, "schedule": [[0, "Keep the person on the left."]]}] * 50}


def test_a_gz_name_is_compressed_and_reads_back_the_same_document(tmp_path):
    write_json(tmp_path / "main.json.gz", DOC, indent=1)
    raw = (tmp_path / "main.json.gz").read_bytes()
    assert raw[:2] == b"\x1f\x8b"  # the gzip magic number
    assert gzip.decompress(raw) == (json.dumps(DOC, indent=1) + "\n").encode()
    assert read_json(tmp_path / "main.json.gz") == DOC
    # 50 copies of one episode compress to a small fraction of the text
    assert len(raw) < len(json.dumps(DOC, indent=1)) / 10
    assert [p.name for p in tmp_path.iterdir()] == ["main.json.gz"]  # its temporary file renamed, none left


def test_a_plain_name_stays_plain_json(tmp_path):
    write_json(tmp_path / "main.json", DOC, separators=(",", ":"))
    assert (tmp_path / "main.json").read_text() == json.dumps(DOC, separators=(",", ":")) + "\n"
    assert read_json(tmp_path / "main.json") == DOC


def test_the_compressed_bytes_do_not_depend_on_when_they_were_written(tmp_path, monkeypatch):
    first = encode_json("a.json.gz", DOC)
    monkeypatch.setattr("time.time", lambda: 2_000_000_000.0)  # gzip stamps the time unless told mtime=0
    assert encode_json("b.json.gz", DOC) == first
    assert first[4:8] == b"\x00\x00\x00\x00"  # the header's MTIME field


@pytest.mark.parametrize("damage", [lambda raw: raw[: len(raw) // 2], lambda raw: b"not gzip" + raw])
def test_a_damaged_gz_file_raises_one_of_the_read_errors(tmp_path, damage):
    write_json(tmp_path / "main.json.gz", DOC)
    (tmp_path / "main.json.gz").write_bytes(damage((tmp_path / "main.json.gz").read_bytes()))
    with pytest.raises(READ_ERRORS):
        read_json(tmp_path / "main.json.gz")
