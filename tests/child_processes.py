"""Which processes a command left running (Linux /proc): for the tests that a SIGTERM leaves no pool workers."""

from pathlib import Path

AVAILABLE = Path("/proc/self/stat").exists()


def children(pid: int) -> list[int]:
    """Processes whose parent is ``pid`` (empty without /proc)."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()  # after "pid (comm)": state, ppid, ...
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def alive(pid: int) -> bool:
    """Running, not a zombie waiting to be reaped."""
    try:
        return (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False
