"""scripts/teacher_gap.py: the teacher's answer on the agent's own steps, and the tables' bins."""

import importlib.util
from pathlib import Path

import numpy as np

from agent_files import TURNER_FILE
from uc_evt_bench.runner.loading import build, resolve
from uc_evt_bench.runner.protocols import make_jobs

_spec = importlib.util.spec_from_file_location("teacher_gap", Path(__file__).parents[1] / "scripts" / "teacher_gap.py")
teacher_gap = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(teacher_gap)


def test_the_teacher_itself_has_no_gap_and_a_random_agent_a_large_one():
    job = make_jobs("speed", "all", 1, seed=7_000_000, env_kwargs=(("max_steps", 120),))[2]  # 2.0 m/s
    assert job.condition.label == "speed=2.0"
    seen, _ = teacher_gap.replay(build(resolve("state-pid")), job)
    seen = np.array(seen)
    assert len(seen) > 0 and np.array_equal(seen[:, 1], seen[:, 2]) and np.array_equal(seen[:, 3], seen[:, 4])
    random_seen, _ = teacher_gap.replay(build(resolve("random")), job)
    random_seen = np.array(random_seen)
    assert np.abs(random_seen[:, 1] - random_seen[:, 2]).mean() > 0.2


def test_bins_count_and_average_the_rows_whose_first_column_falls_inside():
    rows = np.array([[-20.0, -0.5, -1.0], [-16.0, -0.7, -0.6], [0.0, 0.1, 0.0], [30.0, 1.0, 1.0]])
    assert teacher_gap.bin_rows(rows, (-30, -15, -5, 5, 15, 30, 90), (1, 2)) == [
        "| -30 to -15 | 2 | -0.60 | -0.80 |",  # (-0.5 - 0.7) / 2, (-1.0 - 0.6) / 2
        "| -5 to 5 | 1 | +0.10 | +0.00 |",
        "| 30 to 90 | 1 | +1.00 | +1.00 |",  # 30 falls in [30, 90)
    ]
    assert teacher_gap.bin_rows(np.zeros((0, 3)), (1, 5), (1, 2)) == []


def test_agent_kwargs_reach_the_agent_whose_commands_the_tables_average(tmp_path, capsys):
    (tmp_path / "turner.py").write_text(TURNER_FILE)
    teacher_gap.main(["--agent", f"{tmp_path / 'turner.py'}:Turner", "--agent-kwargs", '{"turn": 0.3}',
                      "--protocol", "main", "--scenes", "FlexibleRoom", "--episodes", "1", "--seed", "1000000"])
    out = capsys.readouterr().out
    assert out.startswith(f'{tmp_path / "turner.py"}:Turner {{"turn": 0.3}} against the state PID')
    bearing_table = out.split("\n\n")[1].splitlines()[2:]  # past its header and rule
    rows = [line.split(" | ") for line in bearing_table]
    # the Turner commands forward 0.5 and turn 0.3 on every step, so every bin's means are those
    assert rows and all(r[2] == "+0.30" and r[4] == "+0.50" for r in rows)
