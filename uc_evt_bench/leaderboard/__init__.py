"""The leaderboard: submissions under ``leaderboard/``, their verification, and the tables and plots built from them.

Every number on the leaderboard is recomputed from the per-episode records
with the runner's pure metric functions (``uc_evt_bench.runner.metrics``),
never from a live env; docs/leaderboard.md is the submission guide.
"""
