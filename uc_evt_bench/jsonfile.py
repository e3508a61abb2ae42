"""JSON files, gzip-compressed when the name ends in ``.gz``: results files, traces and leaderboard entries.

A full ``main`` results file is about 0.5 MB of JSON and 60 KB gzipped, and the repository, which keeps every
leaderboard entry and its history, must stay under 50 MB. Plain ``.json`` files stay plain, so a third party's
submission needs no tool to read. Compressed bytes are reproducible (no timestamp in the gzip header): the same
document gives the same file, and git stores a re-written unchanged entry once.
"""

from __future__ import annotations

import gzip
import json
from pathlib import Path

from uc_evt_bench.atomic_write import write_bytes_atomically

GZIP_SUFFIX = ".gz"
# What a damaged file can raise on reading: a truncated gzip stream raises EOFError, a bad header
# gzip.BadGzipFile (an OSError), bytes that are no text UnicodeDecodeError, text that is no JSON JSONDecodeError.
READ_ERRORS = (OSError, EOFError, UnicodeDecodeError, json.JSONDecodeError)


def is_compressed(path: str | Path) -> bool:
    return str(path).endswith(GZIP_SUFFIX)


def read_json(path: str | Path):
    """The document in ``path``, decompressed first when its name ends in ``.gz``."""
    raw = Path(path).read_bytes()
    if is_compressed(path):
        raw = gzip.decompress(raw)
    return json.loads(raw.decode("utf-8"))


def encode_json(path: str | Path, doc, **dumps_kwargs) -> bytes:
    """The bytes :func:`write_json` puts in ``path`` (compressed when its name ends in ``.gz``)."""
    raw = (json.dumps(doc, **dumps_kwargs) + "\n").encode("utf-8")
    return gzip.compress(raw, compresslevel=9, mtime=0) if is_compressed(path) else raw


def write_json(path: str | Path, doc, **dumps_kwargs) -> None:
    """Write ``doc`` atomically (a reader never sees half a file), compressed when the name ends in ``.gz``."""
    write_bytes_atomically(path, encode_json(path, doc, **dumps_kwargs))
