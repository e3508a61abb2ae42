"""How people meet the tracker in a lane too narrow to pass: they wait, give up, and (``gives_way_s``) turn back."""

import numpy as np
import pytest

from uc_evt_bench.world.navigation import OccupancyGrid, PathPlanner
from uc_evt_bench.world.walker import Walker

DT = 0.1


def _lane_planner() -> PathPlanner:
    """An 8 m lane along x, 1.4 m wide (7 cells of 0.2 m; the outer rows are wall): one path at its middle."""
    blocked = np.zeros((40, 7), bool)
    blocked[:, 0] = blocked[:, -1] = blocked[0, :] = blocked[-1, :] = True
    grid = OccupancyGrid(origin_m=(0.0, 0.0), resolution_m=0.2, blocked=blocked, height_m=np.zeros((40, 7)))
    return PathPlanner(grid, 0.25)


def _meet_the_tracker(gives_way_s, seed: int):
    """A person at x 4 m walking east to x 7 m meets the tracker standing 0.6 m ahead of them; 40 steps (4 s)."""
    planner, rng = _lane_planner(), np.random.default_rng(seed)
    w = Walker(x=4.1, y=0.7, yaw=0.0, nominal_speed_mps=1.0, gives_way_s=gives_way_s)
    w.factor, w.factor_left_s = 1.0, 60.0  # one speed all along
    w.path = planner.plan((w.x, w.y), (7.1, 0.7))
    xs = []
    for _ in range(40):
        w.step(DT, planner, rng, tracker_xy=(4.7, 0.7))
        xs.append(w.x)
    return xs


@pytest.mark.parametrize("seed", range(6))
def test_a_person_who_gives_way_waits_one_second_then_turns_back(seed):
    xs = _meet_the_tracker(1.0, seed)
    # Walking on would end within the tracker's personal space (1.1 m) and closer: it stands for 1 s ...
    assert xs[:10] == [pytest.approx(4.1)] * 10
    # ... then takes a way that leads away from the tracker (west), at 1 m/s: 0.1 m per step, 30 steps
    assert xs[-1] == pytest.approx(4.1 - 0.1 * 30, abs=0.15)


def test_one_who_does_not_may_pick_a_way_past_the_tracker_again_and_wait_for_good():
    """Without ``gives_way_s`` (FlexibleRoom's people, as the dataset was collected) they wait the walk's give_up_s
    (2 s), and the new way is any way."""
    xs = _meet_the_tracker(None, 0)
    assert xs[:20] == [pytest.approx(4.1)] * 20
    finals = [_meet_the_tracker(None, seed)[-1] for seed in range(6)]
    assert any(x == pytest.approx(4.1) for x in finals)  # waiting still, 4 s on: an eastward way again
