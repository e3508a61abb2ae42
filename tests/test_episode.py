"""Episode end, the info contract, actions and arguments, on the real FlexibleRoom scene."""

import math

import gymnasium as gym
import numpy as np
import pytest

from uc_evt_bench.task.reward import tracking_reward

STILL = np.zeros(2, np.float32)


def _freeze_target(env, rho_cm=None, theta_deg=None):
    """Stand the target still at (rho, theta) from the tracker, or where it starts (in sight) if not given."""
    world = env.unwrapped.world
    t, w = world.tracker, world.target.walker
    if rho_cm is not None:
        bearing = t.yaw - math.radians(theta_deg)
        w.x, w.y = t.x + rho_cm / 100 * math.cos(bearing), t.y + rho_cm / 100 * math.sin(bearing)
    w.path, w.pause_left_s = [], 1e9


def test_lost_for_51_steps_terminates(make_env):
    env = make_env(distractors=0)
    env.reset(seed=0)
    _freeze_target(env, 300, 180)  # right behind the tracker
    for k in range(1, 51):
        _, _, term, trunc, info = env.step(STILL)
        assert info["lost_steps"] == k and not info["target_visible"] and not (term or trunc)
    _, _, term, trunc, info = env.step(STILL)
    assert term and not trunc and info["end_reason"] == "lost" and info["lost_steps"] == 51


def test_500_steps_truncate(make_env):
    env = make_env(distractors=0, n_switches=0)
    env.reset(seed=1)
    _freeze_target(env)
    for k in range(1, 500):
        _, _, term, trunc, info = env.step(STILL)
        assert not (term or trunc) and info["end_reason"] is None
    _, _, term, trunc, info = env.step(STILL)
    assert trunc and not term and info["end_reason"] == "max_steps" and info["step"] == 500


def test_running_into_the_target_terminates(make_env):
    env = make_env(distractors=0)
    env.reset(seed=2)
    _freeze_target(env, 90, 5)
    _, _, term, _, info = env.step(STILL)
    assert term and info["end_reason"] == "collision"


def test_step_reward_uses_the_ground_truth_and_the_goal_in_force(make_env):
    env = make_env(distractors=0, n_switches=0)
    _, info = env.reset(seed=4)
    _freeze_target(env, 500, 10)
    _, reward, _, _, after = env.step(STILL)
    assert after["rho"] == pytest.approx(500) and after["theta"] == pytest.approx(10)
    assert reward == pytest.approx(tracking_reward(500, 10, info["goal_rho"], info["goal_theta"]))


def test_info_has_the_contract_keys_and_switches_follow_the_schedule(make_env):
    env = make_env()
    obs, info = env.reset(seed=11)
    schedule = info["schedule"]
    assert len(schedule) == 5 and schedule[0][1] == obs["instruction"]
    switched_at = []
    for _ in range(500):
        obs, _, term, trunc, info = env.step(np.array([0.0, 1.0], np.float32))
        assert {"rho", "theta", "goal_rho", "goal_theta", "target_bbox", "target_visible", "lost_steps",
                "instruction_switched", "end_reason"} <= set(info)
        if info["instruction_switched"]:
            switched_at.append(info["step"])
            assert obs["instruction"] == schedule[len(switched_at)][1]
            assert (info["goal_rho"], info["goal_theta"]) == schedule[len(switched_at)][2:]
        if term or trunc:
            break
    assert switched_at == [s for s, *_ in schedule[1:] if s <= info["step"]]


@pytest.mark.parametrize("bad", [[np.nan, 0.0], [0.1, 0.2, 0.3], "forward"])
def test_bad_actions_state_the_contract(make_env, bad):
    env = make_env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be 2 finite numbers"):
        env.unwrapped.step(bad)


def test_out_of_range_actions_are_clipped(make_env):
    a, b = make_env(), make_env()
    a.reset(seed=3)
    b.reset(seed=3)
    for _ in range(5):
        info_a = a.step(np.array([7.0, -9.0]))[4]
        info_b = b.step(np.array([1.0, -1.0]))[4]
    assert info_a["rho"] == info_b["rho"] and info_a["theta"] == info_b["theta"]


def test_unknown_and_bad_arguments_raise(make_env):
    with pytest.raises(TypeError, match="colour_scheme"):
        make_env(colour_scheme="dark")
    with pytest.raises(ValueError, match="obs_size"):
        make_env(obs_size=3)
    from uc_evt_bench.envs.tracking_env import UCEVTEnv

    with pytest.raises(ValueError, match="render_mode"):
        UCEVTEnv(render_mode="ansi")


def test_picture_shows_three_panels(make_env):
    env = make_env(render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (296, 768, 3) and img.dtype == np.uint8
    assert img[:256, 256:512].max() == 255  # the mask panel shows the white target


def test_fixed_layout_when_randomisation_is_off(make_env):
    a, b = make_env(randomise=False), make_env(randomise=False)
    a.reset(seed=1)
    b.reset(seed=2)
    pieces = lambda env: env.unwrapped.world.scene.pieces  # noqa: E731
    assert pieces(a) == pieces(b)
    c = make_env(randomise=False, layout_seed=5)
    c.reset(seed=1)
    assert pieces(c) != pieces(a)


def test_reset_info_names_the_target_and_its_speed(make_env):
    from uc_evt_bench.world.humanoid import load_variants

    env = make_env(target_speed_mps=2.0)
    _, info = env.reset(seed=9)
    assert info["target_speed_mps"] == 2.0
    assert info["target_attributes"] in {v.attributes for v in load_variants()}
    assert env.unwrapped.world.target.walker.nominal_speed_mps == 2.0
    _, info = make_env().reset(seed=9)
    assert 0.5 <= info["target_speed_mps"] <= 1.0


def test_a_speed_range_draws_each_episodes_speed_within_it(make_env):
    env = make_env(target_speed_mps=(1.5, 2.0))
    speeds = {env.reset(seed=s)[1]["target_speed_mps"] for s in range(6)}
    assert len(speeds) == 6 and all(1.5 <= v <= 2.0 for v in speeds)
    # None is the default range (0.5, 1.0): the same draw, so the same speed for one seed
    assert make_env().reset(seed=4)[1]["target_speed_mps"] == make_env(target_speed_mps=(0.5, 1.0)).reset(seed=4)[1][
        "target_speed_mps"]
    for bad in ((2.0, 1.5), (1.0,), -0.1, 6.0, "fast"):
        with pytest.raises(ValueError, match=r"target_speed_mps must be a speed in \[0, 5\] m/s, a \(low, high\)"):
            make_env(target_speed_mps=bad)


@pytest.mark.parametrize("kwargs, message", [
    ({"max_steps": 0}, r"max_steps must be an int >= 1 steps, got 0"),
    ({"max_steps": 2.5}, r"max_steps must be an int >= 1 steps, got 2.5"),
    ({"max_steps": 3}, r"n_switches must be an int in \[0, max_steps = 3\), got 4"),
    ({"distractors": -1}, r"distractors must be None \(the scene's count\) or an int in \[0, 17\] \(one appearance "
                          r"each\), got -1"),
    ({"distractors": 18}, r"distractors must be None \(the scene's count\) or an int in \[0, 17\] \(one appearance "
                          r"each\), got 18"),
    ({"obs_size": 15}, r"obs_size must be an int in \[16, 1024\] pixels, got 15"),
    ({"relative_share": "a"}, r"relative_share must be in \[0, 1\], got 'a'"),
    ({"theta_max_deg": -5}, r"theta_max_deg must be a number in \(0, 180\] degrees, got -5"),
    ({"theta_max_deg": float("nan")}, r"theta_max_deg must be a number in \(0, 180\] degrees, got nan"),
    ({"layout_seed": "x"}, r"layout_seed must be an int >= 0, got 'x'"),
    ({"depth": "yes"}, r"depth must be True or False, got 'yes'"),
    ({"randomise": 1}, r"randomise must be True or False or None, got 1"),
])
def test_an_argument_out_of_its_range_is_named_with_the_range(make_env, kwargs, message):
    with pytest.raises(ValueError, match=message):
        make_env(**kwargs)  # at make, before any reset


def test_a_scene_asking_for_more_distractors_than_appearances_is_refused_at_make(make_env):
    import dataclasses

    from uc_evt_bench.world.scene import SceneSpec, scene_file

    crowded = dataclasses.replace(SceneSpec.load(scene_file("flexible_room")), distractors=18)
    with pytest.raises(ValueError, match=r"scene 'FlexibleRoom' asks for 18 distractors; a scene may have 0 to 17 "):
        make_env(scene=crowded)  # before any reset
    make_env(scene=dataclasses.replace(crowded, distractors=17)).reset(seed=0)  # the most there are appearances for


def test_a_numpy_int_is_an_int(make_env):
    env = make_env(obs_size=np.int64(32), max_steps=np.int32(5), n_switches=np.int64(1))
    obs, _ = env.reset(seed=0)
    assert obs["mask"].shape == (32, 32, 3) and env.observation_space["mask"].shape == (32, 32, 3)


def test_the_env_keeps_its_own_horizon_past_500_steps(make_env):
    """No TimeLimit at 500 under gym.make: max_steps=510 plays 510 steps and says why it ended."""
    from uc_evt_bench.oracle import StatePIDOracle

    assert gym.spec("UCEVT-FlexibleRoom-v0").max_episode_steps is None
    env, oracle = make_env(max_steps=510, target_speed_mps=0.5), StatePIDOracle()
    obs, info = env.reset(seed=0)
    oracle.reset()
    for step in range(1, 511):
        obs, _r, terminated, truncated, info = env.step(oracle.act(obs, info))
        assert (terminated, truncated) == (False, step == 510)
    assert info["end_reason"] == "max_steps" and info["step"] == 510


def test_every_switch_fires_when_windows_are_two_steps_wide(make_env):
    """9 switches in 20 steps: windows of 2 steps +- 0.67, where rounding alone put two switches on one step in 3 of
    these 20 seeds, and every switch after such a pair was skipped."""
    for seed in range(20):
        env = make_env(max_steps=20, n_switches=9)
        _, info = env.reset(seed=seed)
        steps = [row[0] for row in info["schedule"]]
        assert len(steps) == 10 and all(b > a for a, b in zip(steps, steps[1:])), steps
        fired = [env.step(STILL)[4]["instruction_switched"] for _ in range(20)]
        assert sum(fired) == 9 and [k + 1 for k, f in enumerate(fired) if f] == steps[1:]


def test_an_unknown_argument_raises_type_error(make_env):
    with pytest.raises(TypeError, match="max_stepz"):
        make_env(max_stepz=3)


def test_an_env_check_names_what_the_env_takes_or_the_range_it_missed():
    from uc_evt_bench.envs.arguments import check_env

    check_env("UCEVT-FlexibleRoom-v0", {"max_steps": 30}, seed=0)  # good arguments: no error
    with pytest.raises(ValueError, match=r"the env takes no argument 'max_stepz'; it takes scene, obs_size, rgb, "):
        check_env("UCEVT-FlexibleRoom-v0", {"max_stepz": 30}, seed=0)
    with pytest.raises(ValueError, match=r"distractors must be None \(the scene's count\) or an int in \[0, 17\]"):
        check_env("UCEVT-FlexibleRoom-v0", {"distractors": 30}, seed=0)
    with pytest.raises(ValueError, match="Environment `UCEVT-Atlantis` doesn't exist"):
        check_env("UCEVT-Atlantis-v0", {}, seed=0)
