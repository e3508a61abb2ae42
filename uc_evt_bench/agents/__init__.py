"""Agents: the protocol, the observation wrapper for Stable-Baselines3 and the SB3 adapter."""

from uc_evt_bench.agents.observation import GoalObservation, InstructionEncoder
from uc_evt_bench.agents.protocol import Agent, Predictor, is_privileged

__all__ = ["Agent", "Predictor", "is_privileged", "GoalObservation", "InstructionEncoder"]
