"""The rule-based baselines: ``random``, ``state-pid`` and ``planned-oracle`` (privileged oracles) and ``bbox-pid`` (paper, appendix D)."""
