"""AGAP, the Adaptive Goal-Aligned Policy of HIEVT (§3.2, appendix D), trained offline by goal-conditioned CQL-SAC.

- ``config``: frozen dataclasses (network, algorithm, training run);
- ``inputs``: observation → network planes (the mask and the goal box drawn as an image channel);
- ``networks``: goal-state aligner CNN + reward head, LSTM trunk, tanh-Gaussian actor, twin critics (Tables 7–8);
- ``losses``: the tensor maths of equation 5 (CQL(H) + soft Bellman) and SAC's actor / temperature losses;
- ``cql``: the algorithm (one update, state dicts);
- ``replay``: the dataset in memory and the 20-step sequence sampler;
- ``policy``: the inference policy with its LSTM state, and policy files;
- ``evaluate``, ``plot``, ``train``: ``python -m uc_evt_bench.hievt.agap.train``.
"""

from uc_evt_bench.hievt.agap.config import AGAPConfig, CQLConfig, TrainConfig
from uc_evt_bench.hievt.agap.policy import AGAPPolicy, load_policy

__all__ = ["AGAPConfig", "CQLConfig", "TrainConfig", "AGAPPolicy", "load_policy"]
