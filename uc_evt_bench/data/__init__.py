"""The offline dataset: the paper's noisy state-PID teacher (appendix C) recorded as a Minari dataset.

- ``teacher``: goal schedules sampled in the paper's continuous range and the PID with random-action bursts;
- ``records``: the goal box and the IoU reward (equation 4), pure functions;
- ``episode``: one teacher episode as a Minari ``EpisodeBuffer``;
- ``dataset``: create / append / load / replay the Minari dataset;
- ``collect``: ``python -m uc_evt_bench.data.collect --steps N --workers W``.
"""

# The dataset the shipped weights are trained on: the teacher meets targets from 0.5 to 2.0 m/s (see collect).
DEFAULT_DATASET_ID = "ucevt/flexibleroom/noisy-pid-speeds-v0"
