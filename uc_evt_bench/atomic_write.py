"""Files written whole or not at all, and on disk when the call returns.

The bytes go to a hidden temporary file beside the target, are flushed to the disk (``fsync``), and the file is
renamed over the target, whose folder is then flushed too. A reader never sees half a file; a process killed
mid-write leaves the old file; and since the data reach the disk before the rename, a power loss leaves the old
file or the new one, never a renamed file with nothing in it (what a rename before the data's write-back gives
on ext4 and others). Results files, checkpoints, policy files and training logs are written this way.
"""

from __future__ import annotations

import io
import os
import threading
from pathlib import Path


def write_bytes_atomically(path: str | Path, data: bytes) -> None:
    """Replace ``path`` by a file holding ``data`` (its folder is made if missing)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # one temporary name per writer: two processes or threads writing the same target must not share one file
    tmp = path.with_name(f".{path.name}.{os.getpid()}-{threading.get_ident()}.tmp")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:  # a full disk, an interrupt: no temporary file is left behind
        tmp.unlink(missing_ok=True)
        raise
    _fsync_folder(path.parent)


def save_torch_atomically(path: str | Path, obj) -> None:
    """``torch.save(obj, path)`` through :func:`write_bytes_atomically`: a kill mid-save leaves the old file."""
    import torch  # here, not at the top: the runner and the JSON writer import this module without torch

    buffer = io.BytesIO()
    torch.save(obj, buffer)
    write_bytes_atomically(path, buffer.getvalue())


def _fsync_folder(folder: Path) -> None:
    """Flushes the folder's entry for the renamed file (POSIX; Windows has no folder handles to flush)."""
    if os.name != "posix":
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
