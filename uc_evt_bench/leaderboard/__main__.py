"""``python -m uc_evt_bench.leaderboard verify PATH... | build [DIR] | compare FILE... | record ...``
(docs/leaderboard.md).

- ``verify PATH...``: each PATH is a submission folder or a folder of them
  (``leaderboard/``); prints what is wrong and where; exit 1 if any is rejected, 2 if PATH holds none.
- ``build [DIR]``: writes DIR/README.md, leaderboard.csv and the plots (DIR: ``leaderboard``).
- ``compare FILE...``: agents' results files against the first one's agent, paired episode by episode
  (episodes won and lost, the sign test, the return difference); ``LABEL=FILE`` names a file's side, so two
  runs of one agent compare; exit 2 if they cannot be compared (bad input, as for every command).
- ``record ...``: the video and trace recorder, ``python -m uc_evt_bench.video``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from uc_evt_bench.leaderboard.verify import submission_folders, verify
from uc_evt_bench.refusals import Refused, report_refused


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m uc_evt_bench.leaderboard", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    v = sub.add_parser("verify", help="check submissions: schema, protocol seeds, recomputed aggregates, replays")
    v.add_argument("paths", nargs="+", type=Path, help="submission folders, or folders holding them")
    v.add_argument("--replay", type=int, default=3, metavar="N",
                   help="episodes replayed per results file when the agent is installed (0: none; default 3)")
    v.add_argument("--replay-seed", type=int, default=None, help="draws the replayed sample (default: fresh)")
    v.add_argument("--require-replay", action="store_true",
                   help="reject a results file whose agent does not load here, so cannot be replayed, instead of "
                        "noting it (--realtime runs are never replayed); CI verifies the leaderboard so")
    b = sub.add_parser("build", help="write README.md, leaderboard.csv and the plots")
    b.add_argument("folder", nargs="?", type=Path, default=Path("leaderboard"))
    c = sub.add_parser("compare", help="agents against a base on the same episodes: won, lost, sign test")
    c.add_argument("files", nargs="+", help="results files; those of one agent are pooled; LABEL=FILE pools a "
                   "file under LABEL instead (two runs of one agent)")
    c.add_argument("--base", default=None, help="the agent spec (or label) to compare against (default: the first "
                   "file's)")
    sub.add_parser("record", help="videos and traces of chosen episodes (python -m uc_evt_bench.video --help)",
                   add_help=False)
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["record"]:
        from uc_evt_bench.video import main as record

        return record(argv[1:])
    p = parser()
    args = p.parse_args(argv)
    if args.command == "verify" and args.replay < 0:
        p.error(f"--replay must be episodes >= 0 per results file (0: none), got {args.replay}")
    if args.command == "verify" and args.require_replay and args.replay == 0:
        p.error("--require-replay needs episodes to replay: give --replay N with N >= 1, not 0")
    if args.command == "build" and not args.folder.is_dir():
        return report_refused(Refused(f"{args.folder} is not a folder: build takes the leaderboard's folder of "
                                      "submissions (default: leaderboard)"))
    if args.command == "compare":
        from uc_evt_bench.leaderboard.compare import CompareError, compare_files, format_comparison

        try:
            comparisons = compare_files(args.files, args.base)
        except CompareError as e:
            return report_refused(e)
        print("\n\n".join(format_comparison(c) for c in comparisons))
        return 0
    if args.command == "verify":
        folders = [f for path in args.paths for f in submission_folders(path)]
        if not folders:
            return report_refused(Refused(f"no submission folder (one with a submission.json) in "
                                          f"{', '.join(map(str, args.paths))}"))
        reports = [verify(f, args.replay, args.replay_seed, args.require_replay) for f in folders]
        for r in reports:
            print(r.summary())
        rejected = sum(not r.accepted for r in reports)
        print(f"{len(reports) - rejected} accepted, {rejected} rejected")
        return 1 if rejected else 0
    from uc_evt_bench.leaderboard.build import BuildRefused, build  # matplotlib only for the build

    try:
        built = build(args.folder)
    except BuildRefused as e:
        print(f"error: the build needs every submission to pass verify:\n{e}", file=sys.stderr)
        return 1
    for path in (built.readme, built.csv, *built.plots):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
