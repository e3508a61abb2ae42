"""AR, EL, SR and their intervals, with numbers worked by hand."""

import pytest

from uc_evt_bench.runner.metrics import (accumulated_reward, aggregate, bootstrap_ci, condition_key, episode_length,
                                         success_rate)


def rec(env="UCEVT-A-v0", ret=0.0, length=500, max_steps=500, condition="default", seed=0):
    return {"env_id": env, "return": ret, "length": length, "max_steps": max_steps, "condition": condition,
            "seed": seed}


RECORDS = [rec(ret=300.0, length=500), rec(ret=100.0, length=250), rec(ret=-20.0, length=60),
           rec(ret=120.0, length=500)]


def test_point_estimates_count_every_episode_short_ones_included():
    # AR = (300 + 100 - 20 + 120) / 4 = 125; EL = (500 + 250 + 60 + 500) / 4 = 327.5; SR = 2 / 4.
    assert accumulated_reward(RECORDS) == pytest.approx(125.0)
    assert episode_length(RECORDS) == pytest.approx(327.5)
    assert success_rate(RECORDS) == pytest.approx(0.5)


def test_success_is_reaching_the_records_own_horizon():
    assert success_rate([rec(length=30, max_steps=30), rec(length=29, max_steps=30)]) == pytest.approx(0.5)


def test_bootstrap_interval_of_two_values():
    # Resampling [0, 1] twice gives means 0, 0.5, 1 with chances 1/4, 1/2, 1/4, so the 2.5 % and 97.5 %
    # quantiles of 2000 resampled means are 0 and 1.
    assert bootstrap_ci([0.0, 1.0]) == (0.0, 1.0)


def test_bootstrap_interval_of_constant_and_single_values_is_the_value():
    assert bootstrap_ci([7.0, 7.0, 7.0]) == (7.0, 7.0)
    assert bootstrap_ci([3.5]) == (3.5, 3.5)


def test_bootstrap_is_reproducible_and_brackets_the_mean():
    values = [float(v) for v in range(20)]  # mean 9.5
    lo, hi = bootstrap_ci(values)
    assert (lo, hi) == bootstrap_ci(values)
    assert lo < 9.5 < hi
    # The mean of 20 draws from 0..19 has sd sqrt(33.25 / 20) = 1.29, so the interval is about ±2.5.
    assert hi - lo == pytest.approx(2 * 1.96 * 1.289, rel=0.15)


def test_bad_input_is_a_clear_error():
    with pytest.raises(ValueError, match="at least one episode"):
        bootstrap_ci([])
    with pytest.raises(ValueError, match="confidence"):
        bootstrap_ci([1.0], confidence=1.5)


def test_aggregates_keyed_by_env_id_and_condition():
    records = [rec(ret=10.0), rec(ret=20.0, seed=1), rec(ret=5.0, condition="speed=2.0", length=100),
               rec(env="UCEVT-B-v0", ret=1.0, length=10)]
    agg = aggregate(records)
    assert list(agg) == ["UCEVT-A-v0", "UCEVT-A-v0[speed=2.0]", "UCEVT-B-v0"]
    assert agg["UCEVT-A-v0"]["AR"] == pytest.approx(15.0) and agg["UCEVT-A-v0"]["n"] == 2
    assert agg["UCEVT-A-v0"]["AR_ci"] == [10.0, 20.0]
    assert agg["UCEVT-A-v0[speed=2.0]"]["condition"] == "speed=2.0"
    assert agg["UCEVT-A-v0[speed=2.0]"]["SR"] == 0.0
    assert condition_key(records[2]) == "UCEVT-A-v0[speed=2.0]"
