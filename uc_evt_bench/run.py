"""``python -m uc_evt_bench.run --agent NAME``: score an agent on the benchmark's fixed, seeded episodes.

See docs/runner.md for the agent protocol, the protocols and the results file.
"""

from __future__ import annotations

import argparse
import sys
import traceback
from pathlib import Path

from uc_evt_bench.interrupts import Terminated, exit_code, sigterm_as_interrupt
from uc_evt_bench.leaderboard import paper
from uc_evt_bench.refusals import Refused, report_refused
from uc_evt_bench.runner.episode import AgentError, Clock
from uc_evt_bench.runner.evaluate import RunConfig, evaluate
from uc_evt_bench.runner.executors import EXECUTORS, WorkerCrashed
from uc_evt_bench.runner.mkl_branch import MKLBranchMismatch
from uc_evt_bench.runner.protocols import EVALUATION_SEED, PROTOCOLS, parse_env_kwargs, parse_kwargs
from uc_evt_bench.runner.table import format_table


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m uc_evt_bench.run", description=__doc__.splitlines()[0])
    p.add_argument("--agent", required=True,
                   help="registered name (random, state-pid, bbox-pid, or any in the 'uc_evt_bench.agents' entry-point "
                        "group), module:Class, path/to/file.py:Class, or an SB3 model.zip")
    p.add_argument("--agent-kwargs", default=None,
                   help="keyword arguments for the agent's class or function as JSON, e.g. "
                        "'{\"weights\": \"runs/agap/policy.pt\"}' (recorded in the results file; replays use them)")
    p.add_argument("--protocol", default="main", choices=list(PROTOCOLS),
                   help="; ".join(f"{k}: {v.doc}" for k, v in PROTOCOLS.items()))
    p.add_argument("--scenes", default="all", help="'all' or a comma list of env ids or scene names")
    p.add_argument("--episodes", type=int, default=None, help="episodes per scene and condition (default 50)")
    p.add_argument("--seed", type=int, default=EVALUATION_SEED,
                   help=f"episode k uses seed SEED+k (default {EVALUATION_SEED}, the leaderboard's)")
    p.add_argument("--workers", type=int, default=None, help="parallel episodes (default: all cores)")
    p.add_argument("--executor", default="process", choices=list(EXECUTORS),
                   help="process pool (default), serial (this process) or ray (RAY_ADDRESS, else local)")
    p.add_argument("--out", type=Path, default=Path("results.json"),
                   help="results file (gzip-compressed when the name ends in .gz); an existing one is resumed")
    p.add_argument("--overwrite", action="store_true", help="start afresh instead of resuming --out")
    p.add_argument("--env-kwargs", default=None, help='extra env arguments as JSON, e.g. \'{"max_steps": 100}\'')
    timing = p.add_mutually_exclusive_group()
    timing.add_argument("--realtime", action="store_true",
                        help="charge the agent's measured compute time: "
                             "steps that pass meanwhile repeat its last action")
    timing.add_argument("--latency", type=float, default=None, metavar="SECONDS",
                        help="charge a fixed compute time per decision instead (e.g. 2.63 for 0.38 FPS)")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no table")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    with sigterm_as_interrupt():
        return _main(args)


def _main(args: argparse.Namespace) -> int:
    try:
        cfg = RunConfig(agent=args.agent, agent_kwargs=parse_kwargs(args.agent_kwargs, "--agent-kwargs"),
                        protocol=args.protocol, scenes=args.scenes, episodes=args.episodes, seed=args.seed,
                        env_kwargs=parse_env_kwargs(args.env_kwargs),
                        clock=Clock(args.realtime, args.latency), out=args.out, workers=args.workers,
                        executor=args.executor, overwrite=args.overwrite, progress=not args.quiet)
        doc = evaluate(cfg)
    except (Refused, MKLBranchMismatch) as e:  # bad input; any other error is a failure and keeps its traceback
        return report_refused(e)
    except (AgentError, WorkerCrashed) as e:
        print(f"error: {e}\nFinished episodes are kept in {args.out}; rerun the same command to resume.",
              file=sys.stderr)
        return 1
    except Exception:  # a bug in the env or the runner: show it all, and say the finished work is safe
        traceback.print_exc()
        print(f"Finished episodes are kept in {args.out}; rerun the same command to resume.", file=sys.stderr)
        return 1
    except KeyboardInterrupt as e:
        print(f"\n{'terminated' if isinstance(e, Terminated) else 'interrupted'}; finished episodes are kept in "
              f"{args.out}; rerun the same command to resume.", file=sys.stderr)
        return exit_code(e)
    if not args.quiet:
        print(format_table(doc, paper.load()))
    print(f"results: {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
