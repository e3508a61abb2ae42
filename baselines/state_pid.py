"""The privileged state-based PID oracle (paper, appendix C) under its benchmark name ``state-pid``."""

from __future__ import annotations

from uc_evt_bench.oracle import StatePIDOracle


class StatePID(StatePIDOracle):
    """Reads rho, theta and the goal from ``info``: reported as an upper reference, never ranked."""

    privileged = True
    name = "StatePID"
