"""gymnasium's own tools over a UC-EVT scene: the async vector env (worker processes, shared memory) gives the sync
one's observations, the instruction texts included, and the frame stack pads as the space says."""

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector.utils import create_shared_memory, read_from_shared_memory, write_to_shared_memory
from gymnasium.wrappers import FrameStackObservation

from uc_evt_bench.task.instructions import InstructionRows, InstructionSpace, load_instructions

ENV_ID = "UCEVT-FlexibleRoom-v0"


@pytest.mark.parametrize("context", ["fork", "spawn"])  # spawn: workers that import everything afresh
def test_async_workers_give_the_sync_envs_observations_through_instruction_switches_and_resets(context):
    sync = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="sync")
    workers = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="async", vector_kwargs={"context": context})
    try:
        ours, theirs = workers.reset(seed=5)[0], sync.reset(seed=5)[0]
        instructions, ends = {ours["instruction"]}, 0
        rng = np.random.default_rng(0)
        for _ in range(300):  # random actions: a few episodes end and restart, and instructions switch
            assert ours["instruction"] == theirs["instruction"] and type(ours["instruction"]) is tuple
            np.testing.assert_array_equal(ours["mask"], theirs["mask"])
            actions = rng.uniform(-1, 1, (2, 2)).astype(np.float32)
            ours, reward, terminated, truncated, _ = workers.step(actions)
            theirs, sync_reward, *_ = sync.step(actions)
            np.testing.assert_array_equal(reward, sync_reward)
            instructions.add(ours["instruction"])
            ends += int(terminated.sum() + truncated.sum())
        assert len(instructions) > 1 and ends > 0  # the run did cover both
    finally:
        workers.close()
        sync.close()


def test_without_copies_the_instructions_follow_the_envs_as_the_masks_do():
    workers = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="async", vector_kwargs={"copy": False})
    try:
        first = workers.reset(seed=5)[0]
        held, texts = first["instruction"], tuple(first["instruction"])
        assert isinstance(held, InstructionRows)
        for _ in range(300):
            now = workers.step(np.zeros((2, 2), np.float32))[0]["instruction"]
            if tuple(now) != texts:
                break
        assert tuple(now) != texts and held == now  # the reading held from the reset is live
        assert copy.deepcopy(held) == tuple(now) and type(copy.deepcopy(held)) is tuple
        assert pickle.loads(pickle.dumps(held)) == tuple(now)
    finally:
        workers.close()


def test_an_instruction_travels_as_its_row_in_the_table():
    space = InstructionSpace(load_instructions())
    memory = create_shared_memory(space, n=3)
    for index, row in enumerate((5, 0, 41)):
        write_to_shared_memory(space, index, space.instructions[row].text, memory)
    assert np.frombuffer(memory.get_obj(), dtype=np.int32).tolist() == [5, 0, 41]
    read = read_from_shared_memory(space, memory, n=3)
    assert read == tuple(space.instructions[k].text for k in (5, 0, 41)) and len(read) == 3
    assert read[1:] == (space.instructions[0].text, space.instructions[41].text)
    with pytest.raises(ValueError, match="is not one of this space's 42 instruction texts"):
        write_to_shared_memory(space, 0, "Follow me closely.", memory)


def test_a_frame_stack_pads_with_blank_masks_and_the_first_instruction_of_the_table():
    env = FrameStackObservation(gym.make(ENV_ID), 3, padding_type="zero")
    first = env.unwrapped.instruction_space.instructions[0].text
    obs, _ = env.reset(seed=0)
    assert obs["mask"].shape == (3, 64, 64, 3) and obs["mask"][:2].max() == 0 and obs["mask"][2].max() == 255
    assert obs["instruction"][:2] == (first, first) and obs["instruction"][2] != first  # seed 0 starts on another
    assert obs in env.observation_space
    obs = env.step(np.zeros(2, np.float32))[0]
    assert obs["instruction"][0] == first and obs["instruction"][1:] == (obs["instruction"][2],) * 2
    env.close()
