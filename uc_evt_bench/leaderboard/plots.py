"""The leaderboard's PNG plots: SR per scene, SR against target speed, and the goal-switch trace.

Drawn with matplotlib's object API (no pyplot state) on the Agg canvas and stored
as 256-colour palette PNGs (Pillow); PNG metadata is left out so that the same
inputs give the same bytes on one matplotlib and Pillow version. Error bars are
the 95 % bootstrap intervals.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from PIL import Image

from uc_evt_bench.leaderboard.tables import Entry, columns, short
from uc_evt_bench.leaderboard.traces import switch_windows

# Every rebuild's plots stay in the repository's history, so their bytes are kept down: 80 dpi (the wide bar chart
# is still wider than GitHub shows it; session 51) and a 256-colour palette, which looks the same for flat bars and
# lines at a third of the bytes (234 KB -> 80 KB for session 17's three plots). Flat bars alone need no more than 32
# colours; the lines' anti-aliasing and the goal-switch plot's overlapping bands change colour below 256.
DPI = 80
PALETTE_COLOURS = 256
BAR_PALETTE_COLOURS = 32
BEFORE, AFTER = 10, 40  # steps shown around each instruction switch in the goal-switch plot


def _finish(fig: Figure, ax, path: Path, title: str, ylabel: str, drawn: bool, empty: str,
            colours: int = PALETTE_COLOURS) -> None:
    """Title, label, legend (or a note that there is nothing to draw), then the PNG."""
    ax.set_title(title)
    ax.set_ylabel(ylabel)
    if drawn:
        ax.legend(fontsize=8)
    else:
        ax.text(0.5, 0.5, empty, ha="center", va="center", transform=ax.transAxes)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    drawn_png = io.BytesIO()
    fig.savefig(drawn_png, format="png", dpi=DPI, metadata={"Software": None}, bbox_inches="tight")
    Image.open(drawn_png).convert("RGB").quantize(colors=colours).save(path, format="PNG", optimize=True)


def _label(e: Entry) -> str:
    return e.name + (" (privileged)" if e.privileged else "") + (" (partial)" if e.deviations else "")


def _errors(aggs: list[dict | None]) -> np.ndarray:
    return np.array([[a["SR"] - a["SR_ci"][0], a["SR_ci"][1] - a["SR"]] if a else [0.0, 0.0] for a in aggs]).T


def sr_per_scene(rows: list[Entry], path: Path) -> None:
    """Grouped bars: one group per scene of the main protocol, one bar per agent, with the SR interval."""
    keys = columns("main", rows)
    fig = Figure(figsize=(max(6.0, 1.1 * len(keys) + 2), 4.0))
    ax = fig.subplots()
    width = 0.8 / max(1, len(rows))
    for k, e in enumerate(rows):
        aggs = [e.cells.get(key) for key in keys]
        x = np.arange(len(keys)) + (k - (len(rows) - 1) / 2) * width
        ax.bar(x, [a["SR"] if a else 0.0 for a in aggs], width, yerr=_errors(aggs), capsize=2, label=_label(e),
               hatch="//" if e.privileged else None, alpha=0.6 if e.deviations else 1.0)
    ax.set_xticks(np.arange(len(keys)), [short(key) for key in keys], rotation=30, ha="right")
    ax.set_ylim(0, 1.05)
    _finish(fig, ax, path, "main protocol: SR per scene (95 % bootstrap intervals)", "success rate (SR)", bool(rows),
            "no main-protocol submissions", colours=BAR_PALETTE_COLOURS)


def sr_vs_speed(rows: list[Entry], path: Path) -> None:
    """One line per agent: SR at each target speed of the speed protocol."""
    fig = Figure(figsize=(6.0, 4.0))
    ax = fig.subplots()
    for e in rows:
        keys = columns("speed", [e])
        speeds = [float(k.rsplit("speed=", 1)[1].rstrip("]")) for k in keys]
        aggs = [e.cells[k] for k in keys]
        ax.errorbar(speeds, [a["SR"] for a in aggs], yerr=_errors(aggs), marker="o", capsize=3, label=_label(e),
                    linestyle="--" if e.privileged else "-")
    ax.set_xlabel("target speed [m/s]")
    ax.set_ylim(-0.02, 1.05)
    _finish(fig, ax, path, "speed protocol: SR against target speed (FlexibleRoom)", "success rate (SR)", bool(rows),
            "no speed-protocol submissions")


def goal_switch(traces: list[tuple[str, dict]], path: Path, before: int = BEFORE, after: int = AFTER) -> None:
    """Median (and interquartile band) pixel distance between target and goal box centres around each switch."""
    fig = Figure(figsize=(6.5, 4.0))
    ax = fig.subplots()
    steps = np.arange(-before, after + 1)
    drawn = 0
    for label, doc in traces:
        windows = [w for ep in doc["episodes"] for w in switch_windows(ep, before, after)]
        if not windows:
            continue
        d = np.vstack(windows)
        seen = ~np.isnan(d)
        ok = seen.any(axis=0)
        q = np.full((3, d.shape[1]), np.nan)
        q[:, ok] = np.nanpercentile(d[:, ok], [25, 50, 75], axis=0)
        line, = ax.plot(steps, q[1], label=f"{label} ({len(windows)} switches, {len(doc['episodes'])} episodes)")
        ax.fill_between(steps, q[0], q[2], alpha=0.2, color=line.get_color())
        drawn += 1
    sizes = sorted({ep["image_size"] for _, doc in traces for ep in doc["episodes"]}) or [64]
    ax.axvline(0, color="grey", linestyle=":", linewidth=1)
    ax.set_xlabel("steps since the instruction switch (10 Hz)")
    _finish(fig, ax, path, "goal switch: median distance, interquartile band",
            f"target-goal centre distance [px of the {'/'.join(map(str, sizes))}-px mask]", bool(drawn),
            "no traces submitted")
