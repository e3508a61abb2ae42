"""The privileged state-PID oracle: hand-worked control, and feasibility of the task on seeded episodes."""

import numpy as np
import pytest

from uc_evt_bench.oracle import PID, PIDGains, StatePIDOracle


def test_pid_hand_worked():
    pid = PID(PIDGains(5.0, 0.1, 0.05), output_limit=100.0, dt=0.1)
    # first step: 5*10 + 0.1*(10*0.1) + 0 = 50.1
    assert pid(10.0) == pytest.approx(50.1)
    # second: 5*20 + 0.1*(1 + 2) + 0.05*(20-10)/0.1 = 100 + 0.3 + 5 = 105.3
    assert pid(20.0) == pytest.approx(105.3)


def test_oracle_turns_and_drives_towards_the_goal():
    oracle = StatePIDOracle()
    oracle.reset()
    act = oracle.act(None, {"rho": 400.0, "theta": 10.0, "goal_rho": 350.0, "goal_theta": 20.0})
    # 50 cm too far -> full speed forward; target 10 deg left of its goal -> turn left: (-10 + 0.01*(-1)) / 30
    assert act[0] == pytest.approx(1.0)
    assert act[1] == pytest.approx((-10.0 - 0.01) / 30.0)
    assert StatePIDOracle.privileged is True


def test_oracle_keeps_the_target_on_seeded_episodes(make_env):
    env = make_env(target_speed_mps=1.0)
    oracle = StatePIDOracle()
    lengths, returns = [], []
    for seed in range(3):
        obs, info = env.reset(seed=seed)
        oracle.reset(seed)
        done, ret = False, 0.0
        while not done:
            obs, r, term, trunc, info = env.step(oracle.act(obs, info))
            ret += r
            done = term or trunc
        lengths.append(info["step"])
        returns.append(ret)
    assert lengths == [500, 500, 500]
    assert np.mean(returns) > 300  # mean step reward above 0.6
