"""The task's pure parts: reward, goals, instruction table and space, schedules."""

import numpy as np
import pytest

from uc_evt_bench.task.goals import EVALUATION_GOALS, Goal, shifted
from uc_evt_bench.task.instructions import InstructionSpace, load_instructions
from uc_evt_bench.task.reward import collided, lost, target_visible, tracking_reward
from uc_evt_bench.task.schedule import make_schedule, switch_steps


def test_reward_on_the_goal_is_one():
    assert tracking_reward(350, -20, 350, -20) == pytest.approx(1.0)


def test_reward_hand_worked():
    # 1 - |500 - 200| / 750 - |10 - 0| / 90 = 1 - 0.4 - 0.1111 = 0.48889
    assert tracking_reward(500, 10, 200, 0) == pytest.approx(1 - 0.4 - 1 / 9)
    # With the authors' 45 deg normaliser: 1 - 0.4 - 10/45 = 0.37778
    assert tracking_reward(500, 10, 200, 0, theta_max_deg=45) == pytest.approx(0.6 - 2 / 9)
    # Not clipped: the target behind the tracker gives a negative reward. 1 - 0 - 180/90 = -1
    assert tracking_reward(200, 180, 200, 0) == pytest.approx(-1.0)


def test_visibility_and_collision_rules():
    assert target_visible(12, 750, 45) and not target_visible(12, 751, 0) and not target_visible(12, 300, 45.1)
    assert not target_visible(0, 300, 0)
    assert collided(99, 10) and not collided(100, 0) and not collided(50, 90)
    assert not lost(50) and lost(51)


def test_table4_has_the_papers_42_instructions():
    table = load_instructions()
    assert len(table) == 42
    assert sum(i.kind == "absolute" for i in table) == 22
    goals = {(i.rho_cm, i.theta_deg) for i in table if i.kind == "absolute"}
    assert goals == {(g.rho_cm, g.theta_deg) for g in EVALUATION_GOALS}
    deltas = sorted({(i.rho_cm, i.theta_deg) for i in table if i.kind == "relative"})
    assert deltas == [(-150, 0), (0, -20), (0, 20), (150, 0)]


def test_relative_goals_are_kept_in_bounds():
    assert shifted(Goal(200, 0), -150, 0) == Goal(200, 0)  # 50 cm is clamped to the 200 cm bound
    assert shifted(Goal(350, -20), 0, -20) == Goal(350, -25)
    assert shifted(Goal(450, 0), 150, 0) == Goal(600, 0)


def test_bad_instruction_rows_are_rejected_with_the_expected_form():
    with pytest.raises(ValueError, match="'kind': 'absolute'"):
        load_instructions([{"text": "go", "kind": "sideways"}])
    with pytest.raises(ValueError, match="empty"):
        load_instructions([])


def test_instruction_space_samples_reproducibly_and_checks_membership():
    table = load_instructions()
    a, b = InstructionSpace(table, seed=3), InstructionSpace(table, seed=3)
    draws = [a.sample() for _ in range(20)]
    assert draws == [b.sample() for _ in range(20)]
    assert all(a.contains(t) for t in draws)
    assert not a.contains("Do a backflip.") and not a.contains(42)
    assert a.lookup("Move further away.").rho_cm == 150


def test_switch_steps_are_spread_over_the_episode():
    steps = switch_steps(np.random.default_rng(0), 4, 500)
    # windows centred on 100, 200, 300, 400 with +-33 steps of jitter
    for k, s in enumerate(steps):
        assert abs(s - 100 * (k + 1)) <= 34


def test_dense_switch_steps_are_strictly_increasing_and_sparse_ones_unchanged():
    # 249 switches in 500 steps: windows of 2.0 steps +- 0.67, where rounding alone would put two on one step
    steps = switch_steps(np.random.default_rng(0), 249, 500)
    assert all(b > a for a, b in zip(steps, steps[1:])) and steps[0] >= 1 and steps[-1] <= 499
    assert switch_steps(np.random.default_rng(0), 499, 500) == list(range(1, 500))  # one a step
    for seed in range(50):  # the protocols' counts: the draws' own steps, pushed nowhere
        for n in range(5):
            rng, span = np.random.default_rng(seed), 500 / (n + 1)
            drawn = [int(round(span * (k + 1) + rng.uniform(-span / 3, span / 3))) for k in range(n)]
            assert switch_steps(np.random.default_rng(seed), n, 500) == drawn


def test_four_switches_visit_each_goal_once_and_always_change_it():
    table = load_instructions()
    for seed in range(30):
        sched = make_schedule(np.random.default_rng(seed), table, 4, 0.0, 500)
        assert len(sched) == 5 and sched[0].step == 0
        assert sorted((s.goal.rho_cm, s.goal.theta_deg) for s in sched[1:]) == sorted(
            (g.rho_cm, g.theta_deg) for g in EVALUATION_GOALS)
        assert all(a.goal != b.goal for a, b in zip(sched, sched[1:]))
        for s in sched:  # every text matches the goal it sets
            assert s.instruction.kind == "absolute" and (s.instruction.rho_cm, s.instruction.theta_deg) == (
                s.goal.rho_cm, s.goal.theta_deg)


def test_relative_switches_add_their_delta_to_the_goal_in_force():
    table = load_instructions()
    sched = make_schedule(np.random.default_rng(1), table, 4, 1.0, 500)
    for before, after in zip(sched, sched[1:]):
        assert after.instruction.kind == "relative"
        assert after.goal == shifted(before.goal, after.instruction.rho_cm, after.instruction.theta_deg)
        assert after.goal != before.goal
