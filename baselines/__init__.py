"""The rule-based baselines: ``random``, ``bbox-pid`` (paper, appendix D) and the privileged oracles ``state-pid``
and ``planned-oracle``."""
