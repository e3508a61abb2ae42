"""EpisodeReplay: the runner's episode, step by step."""

from uc_evt_bench.runner.episode import make_env, run_episode
from uc_evt_bench.runner.loading import build, resolve
from uc_evt_bench.runner.protocols import make_jobs
from uc_evt_bench.runner.replay import EpisodeReplay


def test_a_replay_yields_every_step_of_the_scored_episode_then_the_end():
    job = make_jobs("main", "FlexibleRoom", 1, seed=1_000_005, env_kwargs=(("max_steps", 40),))[0]
    record = run_episode(build(resolve("state-pid")), "state-pid", make_env(job), job)
    episode = EpisodeReplay(build(resolve("state-pid")), job)
    steps = list(episode)
    assert len(steps) == record["length"] + 1  # one before each step, one at the end
    assert all(a is not None and a.shape == (2,) for _o, _i, a in steps[:-1]) and steps[-1][2] is None
    assert steps[-1][1]["end_reason"] == record["end_reason"]
    assert episode.env.unwrapped.world.tracker is not None  # still open for the ground truth at the end
    episode.close()
