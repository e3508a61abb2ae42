"""Parser benchmark: the paper's protocol (appendix E) plus a geometric check.

    python -m uc_evt_bench.hievt.eval_parser --backend embedded [--instructions FILE]

140 samples cycle through the instruction file (Table 4 by default), each
with a seeded current target position. Two checks per sample:
- ``paper``: appendix E's rules. Absolute goals are judged by the goal box's
  cx and area. The printed area bounds (0.06 between close and far, 0.3 on
  top) are calibrated to the paper's Unreal camera, where they split 200 cm
  from 450 cm; with this project's camera a person at exactly 200 cm covers
  0.046, so we carry the rule over by its meaning: the split is the area of a
  person at sqrt(200 * 450) = 300 cm and the top is 5 times that, the
  paper's ratio. Relative goals are judged by the signs of dw, dh or dcx.
- ``geometric``: through ``bbox_to_polar``: an absolute goal lies within
  +-60 cm and +-6 deg of the instruction's goal; a relative one moves the
  named component the right way by 50-300 cm or 8-35 deg and the other by
  at most 100 cm / 8 deg.
Relative samples start where the paper's full step stays in the goal range.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from pathlib import Path

import numpy as np

from uc_evt_bench.geometry import bbox_to_polar, polar_to_bbox
from uc_evt_bench.hievt.goal import GoalRange
from uc_evt_bench.task.instructions import TABLE4_PATH

TABLE4 = TABLE4_PATH  # the env's own copy of the paper's Table 4


def group_of(item: dict) -> str:
    """close / far / left / right for absolute items; closer / further / more_left / more_right for relative."""
    if item["kind"] == "absolute":
        if item["theta_deg"] < 0:
            return "left"
        if item["theta_deg"] > 0:
            return "right"
        return "close" if item["rho_cm"] < 300 else "far"
    if item["d_rho_cm"] < 0:
        return "closer"
    if item["d_rho_cm"] > 0:
        return "further"
    return "more_left" if item["d_theta_deg"] < 0 else "more_right"


def start_state(item: dict, rng: np.random.Generator, gr: GoalRange = GoalRange()) -> tuple[float, float]:
    """A current (rho, theta) for the sample: anywhere for absolute items; where the step fits for relative ones."""
    lo_r, hi_r, lim = gr.rho_min_cm, gr.rho_max_cm, gr.theta_max_deg
    if item["kind"] == "relative":
        d_r, d_t = item["d_rho_cm"], item["d_theta_deg"]
        lo_r, hi_r = max(lo_r, lo_r - d_r), min(hi_r, hi_r - d_r)
        lo_t, hi_t = max(-lim, -lim - d_t), min(lim, lim - d_t)
    else:
        lo_t, hi_t = -lim, lim
    return float(rng.uniform(lo_r, hi_r)), float(rng.uniform(lo_t, hi_t))


def paper_check(item: dict, goal, delta) -> bool:
    """Appendix E's validity rules (area bounds carried over to this camera, see the module doc)."""
    group = group_of(item)
    if item["kind"] == "relative":
        dcx, _, dw, dh = delta
        return {"closer": dw > 0 and dh > 0, "further": dw < 0 and dh < 0,
                "more_left": dcx < 0, "more_right": dcx > 0}[group]
    cx, _, w, h = goal
    split = _area(polar_to_bbox(math.sqrt(200.0 * 450.0), 0.0))
    if group == "close":
        return split < w * h < 5 * split and 0.4 < cx < 0.6
    if group == "far":
        return 0 < w * h < split and 0.4 < cx < 0.6
    if group == "left":
        return 0 < cx < 0.4
    return 0.6 < cx < 1  # right


def geometric_check(item: dict, goal, start: tuple[float, float]) -> bool:
    """The goal's implied (rho, theta) against the instruction's, through bbox_to_polar."""
    rho, theta = bbox_to_polar(goal)
    if item["kind"] == "absolute":
        return abs(rho - item["rho_cm"]) <= 60 and abs(theta - item["theta_deg"]) <= 6
    d_r, d_t = rho - start[0], theta - start[1]
    if item["d_rho_cm"] != 0:
        return 50 <= d_r * math.copysign(1, item["d_rho_cm"]) <= 300 and abs(d_t) <= 8
    return 8 <= d_t * math.copysign(1, item["d_theta_deg"]) <= 35 and abs(d_r) <= 100


def _area(box) -> float:
    return box[2] * box[3]


def evaluate(aligner, items: list[dict], samples: int = 140, seed: int = 0) -> dict:
    """Per-group accuracy under both checks, latency percentiles, and the failed samples."""
    rng = np.random.default_rng(seed)
    order: list[int] = []
    while len(order) < samples:
        order.extend(rng.permutation(len(items)).tolist())
    groups: dict[str, dict] = {}
    latencies, failures = [], []
    for idx in order[:samples]:
        item = items[idx]
        start = start_state(item, rng)
        result = aligner.align(item["text"], polar_to_bbox(*start))
        latencies.append(result.latency_s)
        ok_paper = result.accepted and paper_check(item, result.bbox, result.delta)
        ok_geo = result.accepted and geometric_check(item, result.bbox, start)
        g = groups.setdefault(group_of(item), {"n": 0, "paper": 0, "geometric": 0})
        g["n"] += 1
        g["paper"] += ok_paper
        g["geometric"] += ok_geo
        if not (ok_paper and ok_geo):
            failures.append({"text": item["text"], "start": start, "bbox": result.bbox, "reason": result.reason,
                             "source": result.source})
    ms = sorted(1000 * t for t in latencies)
    pct = {f"p{q}": ms[min(len(ms) - 1, int(q / 100 * len(ms)))] for q in (50, 90, 99)}
    total = {k: sum(g[k] for g in groups.values()) for k in ("n", "paper", "geometric")}
    return {"groups": groups, "total": total, "latency_ms": {**pct, "mean": statistics.fmean(ms), "max": ms[-1]},
            "failures": failures}


def format_report(report: dict, title: str) -> str:
    """A Markdown table of the report."""
    lines = [f"### {title}", "", "| group | n | paper rule | geometric |", "|---|---|---|---|"]
    for name, g in list(report["groups"].items()) + [("**all**", report["total"])]:
        lines.append(f"| {name} | {g['n']} | {100 * g['paper'] / g['n']:.1f} % | "
                     f"{100 * g['geometric'] / g['n']:.1f} % |")
    lat = report["latency_ms"]
    lines += ["", "latency per instruction [ms]: " + ", ".join(f"{k} {v:.2f}" for k, v in lat.items())]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--backend", default="embedded", choices=["embedded", "openai", "llama-cpp"])
    parser.add_argument("--instructions", type=Path, default=TABLE4, help="JSON file shaped like table4.json")
    parser.add_argument("--samples", type=int, default=140)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1, help="CPU threads for the embedding model")
    parser.add_argument("--no-retrieval", action="store_true", help="turn the eq. 3 correction off")
    parser.add_argument("--base-url"), parser.add_argument("--model"), parser.add_argument("--model-path")
    parser.add_argument("--show-failures", action="store_true")
    args = parser.parse_args(argv)

    from uc_evt_bench.hievt.aligner import SemanticSpatialGoalAligner
    from uc_evt_bench.hievt.encoder import get_encoder

    kwargs = {"openai": {"base_url": args.base_url, "model": args.model},
              "llama-cpp": {"model_path": args.model_path}}.get(args.backend, {})
    if args.no_retrieval:
        aligner = SemanticSpatialGoalAligner(args.backend, memory_bank=None, **kwargs)
    else:
        aligner = SemanticSpatialGoalAligner(args.backend, encoder=get_encoder(threads=args.threads), **kwargs)
        aligner.align("warm up the encoder", None)
    items = json.loads(args.instructions.read_text())["instructions"]
    report = evaluate(aligner, items, args.samples, args.seed)
    print(format_report(report, f"{args.backend} backend on {args.instructions.name}, {args.samples} samples, "
                                f"seed {args.seed}"))
    if args.show_failures:
        for f in report["failures"]:
            print(json.dumps(f))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
