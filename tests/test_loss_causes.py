"""scripts/loss_causes.py: the loss classification, and that its replay is the runner's episode."""

import importlib.util
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from agent_files import TURNER_FILE
from uc_evt_bench.jsonfile import read_json
from uc_evt_bench.runner.episode import make_env, run_episode
from uc_evt_bench.runner.loading import build, resolve
from uc_evt_bench.runner.protocols import make_jobs
from uc_evt_bench.world import categories

SCRIPT = Path(__file__).parents[1] / "scripts" / "loss_causes.py"
_spec = importlib.util.spec_from_file_location("loss_causes", SCRIPT)
loss_causes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(loss_causes)


@pytest.mark.parametrize("rho, theta, cause", [
    (800.0, 10.0, "beyond 7.5 m"),
    (750.0, 10.0, "hidden in view"),  # 750 cm is still in range
    (300.0, -45.5, "out of the side"),
    (800.0, 60.0, "out of the side"),  # both fail: the angle is named
    (300.0, 45.0, "hidden in view"),
])
def test_a_loss_is_named_by_the_visibility_condition_that_fails(rho, theta, cause):
    assert loss_causes.loss_cause(rho, theta) == cause


def test_the_final_unseen_stretch_starts_after_the_last_seen_step():
    assert loss_causes.final_unseen_start([True, True, False, True, False, False]) == 4
    assert loss_causes.final_unseen_start([True, True]) == 2
    assert loss_causes.final_unseen_start([False, False, False]) == 0


def test_a_tracker_that_ended_within_20_cm_of_where_the_stretch_began_held_still():
    positions = [(0.0, 0.0), (1.0, 0.0), (1.1, 0.1), (1.2, 0.1)]
    assert not loss_causes.held_still(positions, 1)  # sqrt(0.2² + 0.1²) = 0.224 m
    assert loss_causes.held_still(positions, 2)  # 0.1 m
    assert loss_causes.held_still(positions, 3)  # a stretch of one step


@pytest.mark.parametrize("cause, end_theta, straight_way, faces", [
    ("hidden in view", -30.0, False, True),
    ("hidden in view", 45.0, False, True),  # the edge of the view still counts
    ("hidden in view", 46.0, False, False),
    ("hidden in view", 10.0, True, False),  # a straight way there: not a way round
    ("beyond 7.5 m", 10.0, False, False),
    (None, 0.0, False, False),
])
def test_a_hidden_target_is_faced_when_within_45_degrees_with_no_straight_way(cause, end_theta, straight_way, faces):
    assert loss_causes.faces_hidden_target(cause, end_theta, straight_way) == faces


@pytest.mark.parametrize("agent", ["random", "state-pid"])
def test_the_replay_is_the_episode_the_runner_scores(agent):
    job = make_jobs("main", "Suburb", 1, seed=1_000_003, env_kwargs=(("max_steps", 150),))[0]
    record = run_episode(build(resolve(agent)), agent, make_env(job), job)
    replayed = loss_causes.replay(build(resolve(agent)), job)
    assert (replayed["end"], replayed["length"]) == (record["end_reason"], record["length"])
    assert replayed["success"] == (record["length"] >= record["max_steps"])
    assert (replayed["cause"] is None) == (record["end_reason"] != "lost")
    assert not replayed["hidden_still"] or replayed["cause"] == "hidden in view"
    assert not replayed["beyond_still"] or replayed["cause"] == "beyond 7.5 m"
    assert not replayed["faces_hidden"] or replayed["cause"] == "hidden in view"
    assert not replayed["turned_past"] or replayed["cause"] is not None
    assert len(replayed["offsets"]) > 0


class _StandStill:
    def reset(self, seed=None):
        self.calls = 0

    def act(self, observation):
        self.calls += 1
        return np.zeros(2, np.float32)


def test_the_planned_oracle_drives_exactly_when_the_mask_shows_no_target():
    from uc_evt_bench.planned_oracle import PlannedOracle

    job = make_jobs("main", "Suburb", 1, seed=1_000_003)[0]
    env, reference_env = make_env(job), make_env(job)
    agent = _StandStill()
    over = loss_causes.HandOver(agent, env)
    over.reset(seed=job.seed)
    obs, info = env.reset(seed=job.seed)
    over.attach(env)
    reference_env.reset(seed=job.seed)
    reference = PlannedOracle(reference_env)
    reference.reset(job.seed)
    assert (obs["mask"] == 255).all(axis=-1).any()  # the episode starts with the target in view
    shown = over.act(obs, info)
    assert np.array_equal(shown, [0.0, 0.0]) and over.handed_over == 0
    blank = {**obs, "mask": np.zeros_like(obs["mask"])}  # the same step with the target gone from the mask
    reference.act(obs, info)
    hidden = over.act(blank, info)
    np.testing.assert_array_equal(hidden, reference.act(blank, info))  # the oracle's own action, in step
    assert hidden[0] > 0.0 and over.handed_over == 1  # 3-4.5 m from the target, the oracle walks towards it
    assert agent.calls == 2  # the agent acted on both steps, so its memory stays in step
    env.close(), reference_env.close()


def test_the_hand_over_leaves_a_loss_made_with_the_target_in_the_mask():
    # The random walk lets the target walk beyond 7.5 m while the mask still shows it: the oracle drives on the one
    # step the target left the mask, and the loss is the same.
    job = make_jobs("main", "Suburb", 1, seed=1_000_004, env_kwargs=(("max_steps", 200),))[0]
    alone = loss_causes.replay(build(resolve("random")), job)
    helped = loss_causes.replay(build(resolve("random")), job, hand_over="hidden")
    assert alone["handed_over"] == 0.0
    assert helped["handed_over"] == pytest.approx(1 / helped["length"])
    assert alone["cause"] == helped["cause"] == "beyond 7.5 m"


def test_a_tracker_pinned_for_half_a_second_under_forward_commands_is_driven_by_the_oracle_for_2_s():
    job = make_jobs("main", "FlexibleRoom", 1, seed=1_000_005)[0]
    env = make_env(job)
    over = loss_causes.HandOver(_StandStill(), env, pinned=True)
    over.reset(seed=job.seed)
    env.reset(seed=job.seed)
    over.attach(env)
    tracker = env.unwrapped.world.tracker

    def step(forward, moved_m=0.0):
        tracker.x += moved_m
        over.last_forward = forward  # as act() leaves it after the agent's own command was taken
        return over._pinned_now()

    assert not step(1.0)  # the first step has nothing to compare with
    assert [step(1.0) for _ in range(4)] == [False] * 4  # 4 steps unmoved: 0.4 s
    assert not step(1.0, moved_m=0.02)  # 2 cm: it moved, the count starts again
    assert [step(1.0) for _ in range(4)] == [False] * 4
    assert not step(0.4)  # a forward command of 0.4 does not count as pushing
    assert [step(1.0) for _ in range(4)] == [False] * 4
    assert step(1.0)  # the 5th unmoved push in a row
    assert [step(0.0) for _ in range(19)] == [True] * 19  # the oracle drives 20 steps, whatever the agent asks
    assert not step(0.0)
    env.close()


def _hand_over_at_start(blocked, seed=1_000_005):
    """A HandOver over a still agent, attached to a FlexibleRoom episode just reset."""
    job = make_jobs("main", "FlexibleRoom", 1, seed=seed)[0]
    env = make_env(job)
    over = loss_causes.HandOver(_StandStill(), env, blocked=blocked)
    over.reset(seed=job.seed)
    obs, info = env.reset(seed=job.seed)
    over.attach(env)
    return env, over, obs, info


def test_with_blocked_on_the_map_the_oracle_drives_exactly_while_it_chases_a_target_in_the_mask():
    env, over, obs, info = _hand_over_at_start("map")
    world = env.unwrapped.world
    tracker, walker, grid, free = world.tracker, world.target.walker, world.scene.grid, over.oracle.planner.free
    here = grid.cell(tracker.x, tracker.y)
    # A free cell 2-5 m away that the tracker cannot walk straight to (the room's furniture stands between).
    behind = next(c for c in map(tuple, np.argwhere(free)) if 2.0 < math.dist(grid.centre(*c), (tracker.x, tracker.y))
                  < 5.0 and not over.oracle.planner.line_is_walkable(here, c))
    seen = {**info, "target_visible": True}
    assert over.oracle.planner.line_is_walkable(here, grid.cell(walker.x, walker.y))  # the episode's start
    assert np.array_equal(over.act(obs, seen), [0.0, 0.0]) and over.handed_over == 0
    walker.x, walker.y = grid.centre(*behind)  # the oracle reads where the target stands
    planned = over.act(obs, seen)
    assert over.oracle.chasing and over.handed_over == 1 and not np.array_equal(planned, [0.0, 0.0])
    env.close()


def test_with_blocked_in_the_mask_the_oracle_drives_from_the_second_view_with_structure_on_the_walk():
    env, over, obs, info = _hand_over_at_start("mask")
    mask = np.zeros((64, 64, 3), np.uint8)
    mask[16:48, 30:34] = 255  # a target 2 m ahead: its feet at row 48 (0.75 of the height)
    walled = mask.copy()
    walled[56:, 20:44] = categories.PALETTE[categories.WALL]  # a wall on the ground 1.0-1.3 m ahead
    actions = [over.act({**obs, "mask": m}, info) for m in (mask, walled, walled, walled)]
    assert over.handed_over == 2  # the views before the second walled one are the agent's
    assert all(np.array_equal(a, [0.0, 0.0]) for a in actions[:2])
    env.close()


def test_agent_kwargs_reach_the_agent_and_two_workers_give_the_rows_of_one(tmp_path, capsys):
    (tmp_path / "turner.py").write_text(TURNER_FILE)
    agent = f"{tmp_path / 'turner.py'}:Turner"
    args = ["--agent", agent, "--scenes", "FlexibleRoom", "--episodes", "2", "--seed", "1000000",
            "--agent-kwargs", '{"turn": 1.0}']
    loss_causes.main(args)
    one = capsys.readouterr().out
    lines = one.splitlines()
    assert lines[0] == f'{agent} {{"turn": 1.0}}, main, 2 episodes per cell from seed 1000000'
    # a tracker circling at full turn loses the target out of its side, never hidden in front of it
    cells = lines[3].split(" | ")
    assert cells[0] == "| UCEVT-FlexibleRoom-v0" and cells[1:5] == ["0.00", "0", "2", "0"]
    two = subprocess.run([sys.executable, str(SCRIPT), *args, "--workers", "2", "--out", str(tmp_path / "rows.json")],
                         capture_output=True, text=True)
    assert two.returncode == 0, two.stderr
    assert two.stdout == one
    doc = read_json(tmp_path / "rows.json")  # the table's episodes, one row each, in the protocol's order
    assert (doc["agent"], doc["agent_kwargs"], doc["protocol"], doc["seed"]) == (agent, {"turn": 1.0}, "main", 1000000)
    rows = [(r["env_id"], r["condition"], r["index"], r["episode_seed"], r["end"], r["cause"], r["hidden_behind"])
            for r in doc["episodes"]]
    assert rows == [("UCEVT-FlexibleRoom-v0", "default", k, 1000000 + k, "lost", "out of the side", None)
                    for k in (0, 1)]


def test_agent_kwargs_the_agent_rejects_are_a_clear_error(tmp_path):
    (tmp_path / "turner.py").write_text(TURNER_FILE)
    with pytest.raises(SystemExit, match=r"error: agent .*turner.py:Turner.*--agent-kwargs \{'spin': 1\} failed"):
        loss_causes.main(["--agent", f"{tmp_path / 'turner.py'}:Turner", "--agent-kwargs", '{"spin": 1}'])


def _paint(mask, name, rows, cols):
    mask[rows, cols] = categories.PALETTE[categories.BY_NAME[name]]


def test_what_hid_the_target_is_the_hider_with_most_pixels_in_the_box_a_person_there_would_fill():
    # A person 300 cm straight ahead fills, in a 64-pixel mask, columns 29-34 (x 29.17-34.83: width 0.5 * 0.53 m /
    # 3 m) and rows 24-42 (y 24.0-42.67: from 0.5 - 0.5 * 0.75 / 3 to 0.5 + 0.5 * 1.0 / 3 of the height).
    mask = np.zeros((64, 64, 3), np.uint8)
    assert loss_causes.hidden_behind(mask, 300.0, 0.0) is None  # floor and sky hide nothing
    _paint(mask, "wall", slice(None), slice(0, 31))  # in the box: columns 29-30 ...
    _paint(mask, "obstacle", slice(40, None), slice(None))  # ... over rows 24-39, 2 x 16 = 32; obstacle 3 x 6 = 18
    assert loss_causes.hidden_behind(mask, 300.0, 0.0) == "wall"
    _paint(mask, "vehicle", slice(None), slice(35, None))  # column 35 lies past the box's right edge
    assert loss_causes.hidden_behind(mask, 300.0, 0.0) == "wall"
    _paint(mask, "vehicle", slice(None), slice(33, None))  # columns 33-34, rows 24-42: 2 x 19 = 38 > 32
    assert loss_causes.hidden_behind(mask, 300.0, 0.0) == "vehicle"
    tie = np.zeros((64, 64, 3), np.uint8)
    _paint(tie, "person", slice(24, 43), slice(29, 30))
    _paint(tie, "obstacle", slice(24, 43), slice(34, 35))  # 19 pixels each: the first of HIDERS is named
    assert loss_causes.hidden_behind(tie, 300.0, 0.0) == "obstacle"


def test_a_folder_for_out_is_refused_before_any_episode(tmp_path):
    with pytest.raises(SystemExit, match=f"error: --out {tmp_path} is a folder; expected a JSON file's path"):
        loss_causes.main(["--agent", "random", "--out", str(tmp_path)])
