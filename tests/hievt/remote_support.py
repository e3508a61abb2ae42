"""What the two remote-model baselines (vla, vlm) share in their tests: an unusable answer's outcome."""

import numpy as np


def assert_stops_for_the_step_and_is_counted(agent, observation: dict, why: str) -> None:
    """The step's action is a stop, the failure is counted with its reason, and a reset clears the count."""
    np.testing.assert_array_equal(agent.act(observation), np.float32([0.0, 0.0]))
    assert len(agent.failures) == 1 and why in agent.failures[0]
    agent.reset()
    assert agent.failures == []
