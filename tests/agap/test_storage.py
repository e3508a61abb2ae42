"""Policy files store weights as float32, float16 or int8 rows; every storage loads to the same actions each time."""

import numpy as np
import pytest
import torch

from uc_evt_bench.hievt.agap.config import AGAPConfig
from uc_evt_bench.hievt.agap.networks import RecurrentTrunk, TanhGaussianActor
from uc_evt_bench.hievt.agap.policy import POLICY_FORMAT, POLICY_FORMAT_INT8, AGAPPolicy, load_policy
from uc_evt_bench.hievt.agap.storage import int8_rows, stored_state, widened_state


def test_int8_rows_by_hand():
    # row 0: s = 1.27 / 127 = 0.01, so -0.635 / s = -63.5 rounds to the even -64 and 0.004 to 0;
    # row 1, all zeros, gets s = 1 and stays zeros
    q, s = int8_rows(torch.tensor([[1.27, -0.635, 0.004], [0.0, 0.0, 0.0]]))
    assert q.dtype == torch.int8 and q.tolist() == [[127, -64, 0], [0, 0, 0]]
    assert s.shape == (2, 1) and s[0, 0].item() == pytest.approx(0.01) and s[1, 0].item() == 1.0
    widened = widened_state({"w": q, "w.int8_scale": s})
    assert set(widened) == {"w"} and widened["w"].dtype == torch.float32
    assert widened["w"][0].tolist() == pytest.approx([1.27, -0.64, 0.0])


def test_int8_keeps_vectors_and_rounds_each_weight_within_half_a_row_step():
    torch.manual_seed(0)
    state = {"conv": torch.randn(16, 2, 8, 8), "fc": torch.randn(256, 1152) * 0.03, "bias": torch.randn(256),
             "steps": torch.tensor(3)}
    stored = stored_state(state, "int8")
    assert stored["conv"].dtype == torch.int8 and stored["conv.int8_scale"].shape == (16, 1, 1, 1)
    assert torch.equal(stored["bias"], state["bias"]) and torch.equal(stored["steps"], state["steps"])
    back = widened_state(stored)
    for name in ("conv", "fc"):
        step = stored[name + ".int8_scale"]
        assert torch.all((back[name] - state[name]).abs() <= step / 2 + 1e-7)
        # the largest weight of each row is kept (to rounding): it sets the row's scale
        rows = state[name].reshape(len(state[name]), -1)
        assert torch.allclose(back[name].reshape(len(rows), -1).abs().amax(1), rows.abs().amax(1))


def test_an_unknown_storage_or_a_scale_on_a_float_entry_is_refused():
    with pytest.raises(ValueError, match="'float32', 'float16', 'int8'"):
        stored_state({"w": torch.ones(2, 2)}, "bfloat16")
    with pytest.raises(ValueError, match="expected torch.int8"):
        widened_state({"w": torch.ones(2, 2), "w.int8_scale": torch.ones(2, 1)})


def _policy() -> AGAPPolicy:
    cfg = AGAPConfig()
    torch.manual_seed(3)
    return AGAPPolicy(cfg, RecurrentTrunk(cfg).eval(), TanhGaussianActor(cfg).eval(), training={"update": 7})


def _actions(policy: AGAPPolicy, steps: int = 30) -> np.ndarray:
    rng = np.random.default_rng(4)
    policy.reset()
    out = []
    for t in range(steps):
        mask = np.zeros((64, 64, 3), np.uint8)
        left = 10 + t
        mask[20:44, left:left + 6] = 255
        mask[50:, :, 1] = rng.integers(0, 2, (14, 64)) * 255  # a floor-like other category
        out.append(policy.act(mask, (0.5, 0.55, 0.1, 0.3)))
    return np.array(out)


@pytest.mark.parametrize("storage, fmt, max_ratio", [("float32", POLICY_FORMAT, 1.01),
                                                     ("float16", POLICY_FORMAT, 0.51),
                                                     ("int8", POLICY_FORMAT_INT8, 0.26)])
def test_each_storage_reloads_to_the_same_actions_every_time_at_its_size(tmp_path, storage, fmt, max_ratio):
    policy = _policy()
    policy.save(tmp_path / "full.pt")
    policy.save(tmp_path / f"{storage}.pt", storage)
    assert torch.load(tmp_path / f"{storage}.pt", weights_only=True)["format"] == fmt
    assert (tmp_path / f"{storage}.pt").stat().st_size <= max_ratio * (tmp_path / "full.pt").stat().st_size
    first, second = load_policy(tmp_path / f"{storage}.pt"), load_policy(tmp_path / f"{storage}.pt")
    assert first.training == {"update": 7}
    np.testing.assert_array_equal(_actions(first), _actions(second))
    # a rounded policy is a neighbour of the float32 one, not the same policy
    gap = np.abs(_actions(first) - _actions(policy)).max()
    assert gap == 0 if storage == "float32" else 0 < gap < 0.05


def test_a_file_of_another_format_is_refused_by_name(tmp_path):
    d = _policy().to_dict("int8")
    d["format"] = "agap-policy-v9"
    torch.save(d, tmp_path / "p.pt")
    with pytest.raises(ValueError, match="'agap-policy-v9', expected 'agap-policy-v1' or 'agap-policy-v2'"):
        load_policy(tmp_path / "p.pt")


def test_a_file_that_is_no_policy_is_refused_saying_what_was_expected(tmp_path):
    (tmp_path / "notes.txt").write_text("# not a torch file\n")
    torch.save([1, 2], tmp_path / "list.pt")
    with pytest.raises(ValueError, match=r"notes.txt: not a policy file of AGAPPolicy.save or a training checkpoint "
                                         r"\(torch.load with weights_only=True: UnpicklingError\)"):
        load_policy(tmp_path / "notes.txt")
    with pytest.raises(ValueError, match=r"list.pt: not a policy file .* \(holds a list\)"):
        load_policy(tmp_path / "list.pt")


def test_compact_writes_the_smaller_file_and_measures_its_action_gap_on_seeded_episodes(tmp_path, capsys):
    from uc_evt_bench.hievt.agap.compact import action_gap, main

    policy = _policy()
    policy.save(tmp_path / "full.pt")
    main([str(tmp_path / "full.pt"), str(tmp_path / "small.pt"), "--storage", "int8", "--episodes", "0"])
    assert "small.pt: 0.41 MB (from 1.58 MB)" in capsys.readouterr().out
    assert not np.any(action_gap(policy, load_policy(tmp_path / "full.pt"), episodes=1))
    gaps = action_gap(policy, load_policy(tmp_path / "small.pt"), episodes=1)
    assert len(gaps) > 1 and 0 < gaps.max() < 0.05
    with pytest.raises(SystemExit):
        main([str(tmp_path / "full.pt"), str(tmp_path / "x.pt"), "--episodes", "-1"])
    assert "--episodes must be 0 or more, got -1" in capsys.readouterr().err


def test_a_save_cut_short_leaves_the_old_policy_file_whole(tmp_path, monkeypatch):
    # compact writes the shipped file in place: a save killed half-way (here torch.save raising after 100 bytes)
    # must leave the old file loading to the old actions, and no temporary file beside it.
    path = tmp_path / "hievt.pt"
    policy = _policy()
    policy.save(path, "int8")
    before = _actions(load_policy(path))

    def killed_half_way(obj, f):
        f.write(b"\x00" * 100)
        raise KeyboardInterrupt

    monkeypatch.setattr(torch, "save", killed_half_way)
    with pytest.raises(KeyboardInterrupt):
        policy.save(path, "float16")
    monkeypatch.undo()
    np.testing.assert_array_equal(_actions(load_policy(path)), before)
    assert [p.name for p in tmp_path.iterdir()] == ["hievt.pt"]
