"""The rule-based baselines: ``random``, ``state-pid`` (privileged oracle) and ``bbox-pid`` (paper, appendix D)."""
