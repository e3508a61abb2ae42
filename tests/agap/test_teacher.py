"""The teacher of appendix C and the IoU reward of equation 4, on hand-worked numbers."""

import numpy as np
import pytest

from uc_evt_bench.data.records import goal_box, iou_reward
from uc_evt_bench.data.teacher import NoisyPIDTeacher, goal_at, sample_goal_schedule
from uc_evt_bench.oracle import StatePIDOracle
from uc_evt_bench.task.goals import Goal


def test_goals_are_uniform_in_the_papers_range_and_switch_in_order():
    rng = np.random.default_rng(0)
    schedules = [sample_goal_schedule(rng, 4, 500) for _ in range(200)]
    goals = [s.goal for sched in schedules for s in sched]
    rhos, thetas = np.array([g.rho_cm for g in goals]), np.array([g.theta_deg for g in goals])
    assert rhos.min() > 200 and rhos.max() < 600 and thetas.min() > -25 and thetas.max() < 25
    assert rhos.mean() == pytest.approx(400, abs=10) and thetas.mean() == pytest.approx(0, abs=1.5)
    for sched in schedules:
        steps = [s.step for s in sched]
        assert len(sched) == 5 and steps[0] == 0 and steps == sorted(set(steps)) and steps[-1] < 500
    sched = schedules[0]
    assert goal_at(sched, 0) == sched[0].goal
    assert goal_at(sched, sched[1].step - 1) == sched[0].goal and goal_at(sched, sched[1].step) == sched[1].goal


def test_without_noise_the_teacher_is_the_state_pid():
    teacher, pid = NoisyPIDTeacher(np.random.default_rng(0), random_prob=0.0), StatePIDOracle()
    goal = Goal(300.0, 10.0)
    for rho, theta in [(400.0, 0.0), (390.0, 2.0), (350.0, 12.0)]:
        action, noisy = teacher.act(rho, theta, goal)
        expected = pid.act(None, {"rho": rho, "theta": theta, "goal_rho": 300.0, "goal_theta": 10.0})
        assert not noisy and np.array_equal(action, expected)


def test_noise_bursts_hold_a_random_action_for_one_to_four_steps():
    teacher = NoisyPIDTeacher(np.random.default_rng(1), random_prob=0.15, max_hold=4)
    flags, actions = [], []
    for _ in range(20_000):
        a, noisy = teacher.act(400.0, 0.0, Goal(400.0, 0.0))  # on goal: the PID's action is 0
        flags.append(noisy)
        actions.append(a)
    flags = np.array(flags)
    # a burst starts with p = 0.15 on a PID step and lasts E[L] = 2.5 steps: 2.5 / (2.5 + 0.85 / 0.15) = 0.306
    assert flags.mean() == pytest.approx(2.5 / (2.5 + 0.85 / 0.15), abs=0.02)
    runs, k = [], 0
    while k < len(flags):  # runs of one identical noise action
        if flags[k]:
            j = k
            while j + 1 < len(flags) and flags[j + 1] and np.array_equal(actions[j + 1], actions[k]):
                j += 1
            runs.append(j - k + 1)
            k = j + 1
        else:
            assert np.array_equal(actions[k], np.zeros(2, np.float32))
            k += 1
    assert set(runs) == {1, 2, 3, 4}
    assert np.abs(np.array(actions)).max() <= 1.0


def test_iou_reward_is_equation_4():
    box = goal_box(350.0, 0.0)
    assert all(0.0 <= v <= 1.0 for v in box) and box[0] == pytest.approx(0.5)
    assert iou_reward(box, box) == pytest.approx(1.0)
    assert iou_reward(box, None) == 0.0
    assert iou_reward((0.5, 0.5, 0.2, 0.4), (0.6, 0.5, 0.2, 0.4)) == pytest.approx(0.1 * 0.4 / (2 * 0.08 - 0.04))


def test_an_unknown_expert_is_refused_with_the_known_ones():
    from uc_evt_bench.data.episode import TeacherConfig
    from uc_evt_bench.data.teacher import make_expert

    known = r"\('state-pid', 'pid-planned', 'planned-oracle', 'state-pid-exit'\)"
    with pytest.raises(ValueError, match=rf"expert must be one of {known}, got 'planned'"):
        TeacherConfig(expert="planned")
    with pytest.raises(ValueError, match="expert must be one of"):
        make_expert("pid")
    with pytest.raises(ValueError, match="pass the env"):
        make_expert("pid-planned")


def test_the_exit_backing_expert_backs_away_turning_at_full_rate_only_while_the_target_is_outside_the_view():
    from uc_evt_bench.data.teacher import make_expert
    from uc_evt_bench.oracle import ExitBackingPID

    expert, pid = make_expert("state-pid-exit"), StatePIDOracle()
    assert type(expert) is ExitBackingPID
    seen = {"rho": 400.0, "theta": 44.0, "goal_rho": 350.0, "goal_theta": 0.0}  # inside the 90° view
    # the PID's own action there: forward 5 * 50 cm / 100 cm/s, clipped to 1; turn 1.0 * 44° / 30 deg/s, clipped
    assert np.array_equal(expert.act(None, seen), pid.act(None, seen))
    assert np.allclose(expert.act(None, seen), [1.0, 1.0])
    for theta, turn in ((46.0, 1.0), (-120.0, -1.0)):  # outside it: full speed back, full rate towards the target
        assert np.array_equal(expert.act(None, {**seen, "theta": theta}), np.array([-1.0, turn], np.float32))
    expert.reset()
    expert.act(None, {**seen, "theta": 60.0})  # the PID ran on the hidden step too: its state is the PID's
    pid.reset()
    pid.act(None, {**seen, "theta": 60.0})
    assert expert.speed.integral == pid.speed.integral and expert.angle.previous == pid.angle.previous == 60.0


def test_the_planned_expert_gets_the_teachers_goal_not_the_envs():
    import gymnasium as gym

    import uc_evt_bench  # noqa: F401
    from uc_evt_bench.data.teacher import make_expert

    env = gym.make("UCEVT-FlexibleRoom-v0", scene="flexible_room_occluders")
    _obs, info = env.reset(seed=3)
    teacher = NoisyPIDTeacher(np.random.default_rng(0), random_prob=0.0, expert=make_expert("pid-planned", env))
    reference = make_expert("pid-planned", env)
    goal = Goal(580.0, -20.0)
    action, noisy = teacher.act(info["rho"], info["theta"], goal, info)
    expected = reference.act(None, {**info, "goal_rho": 580.0, "goal_theta": -20.0})
    assert not noisy and np.array_equal(action, expected)
    assert not np.array_equal(expected, reference.act(None, info))  # the env's own goal would give another action
    env.close()


def test_the_planned_oracle_expert_holds_the_teachers_goal_and_keeps_its_chase_over_a_switch():
    import gymnasium as gym

    import uc_evt_bench  # noqa: F401
    from uc_evt_bench.data.teacher import make_expert
    from uc_evt_bench.planned_oracle import PlannedAtTaskDistance

    env = gym.make("UCEVT-Supermarket-v0")
    _obs, info = env.reset(seed=5)
    expert = make_expert("planned-oracle", env)
    assert type(expert) is PlannedAtTaskDistance and expert.FOLLOW_WITHIN_CM is None
    teacher = NoisyPIDTeacher(np.random.default_rng(0), random_prob=0.0, expert=expert)
    reference = make_expert("planned-oracle", env)
    for _ in range(3):  # the same steps as the oracle alone, towards the teacher's goal
        action, noisy = teacher.act(info["rho"], info["theta"], Goal(560.0, 10.0), info)
        expected = reference.act(None, {**info, "goal_rho": 560.0, "goal_theta": 10.0})
        assert not noisy and np.array_equal(action, expected)
        _obs, _r, _t, _tr, info = env.step(action)
    footprints = list(expert.trail)
    assert footprints  # it saw the target and recorded where it walked
    teacher.new_goal()
    assert list(expert.trail) == footprints  # a switch restarts the PID, not the chase
    env.close()
