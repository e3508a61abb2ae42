"""Instructions as data (the paper's Table 4 by default) and the seeded instruction space."""

from __future__ import annotations

import json
import multiprocessing as mp
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.spaces import Space
from gymnasium.vector.utils import create_shared_memory, read_from_shared_memory, write_to_shared_memory
from gymnasium.wrappers.utils import create_zero_array

from uc_evt_bench.assets import ASSETS
from uc_evt_bench.task.goals import Goal, shifted

TABLE4_PATH = ASSETS / "instructions" / "table4.json"


@dataclass(frozen=True)
class Instruction:
    """One instruction text and the goal it sets: absolute (rho*, theta*) or relative (d_rho, d_theta)."""

    text: str
    kind: str  # "absolute" or "relative"
    rho_cm: float = 0.0  # absolute: the goal; relative: the change
    theta_deg: float = 0.0

    def apply(self, current: Goal) -> Goal:
        """The goal after this instruction, given the goal in force."""
        if self.kind == "absolute":
            return Goal(self.rho_cm, self.theta_deg)
        return shifted(current, self.rho_cm, self.theta_deg)


def load_instructions(source: str | Path | Sequence[dict] | None = None) -> tuple[Instruction, ...]:
    """Instructions from a JSON file like ``envs_assets/instructions/table4.json`` or a list of rows.

    A row is ``{"text", "kind": "absolute", "rho_cm", "theta_deg"}`` or
    ``{"text", "kind": "relative", "d_rho_cm", "d_theta_deg"}``.
    """
    if source is None or isinstance(source, (str, Path)):
        rows = json.loads(Path(source or TABLE4_PATH).read_text())["instructions"]
    else:
        rows = list(source)
    out = []
    for k, row in enumerate(rows):
        try:
            kind = row["kind"]
            if kind == "absolute":
                out.append(Instruction(str(row["text"]), kind, float(row["rho_cm"]), float(row["theta_deg"])))
            elif kind == "relative":
                out.append(Instruction(str(row["text"]), kind, float(row["d_rho_cm"]), float(row["d_theta_deg"])))
            else:
                raise KeyError("kind")
        except (KeyError, TypeError, ValueError):
            raise ValueError(f"instruction row {k} must be {{'text', 'kind': 'absolute', 'rho_cm', 'theta_deg'}} or "
                             f"{{'text', 'kind': 'relative', 'd_rho_cm', 'd_theta_deg'}}, got {row!r}") from None
    if not out:
        raise ValueError("the instruction table is empty")
    if len({i.text for i in out}) != len(out):
        raise ValueError("instruction texts must be unique")
    return tuple(out)


class InstructionSpace(Space[str]):
    """The instruction texts of a table: samples, checks membership and reproduces under a seed.

    Like Minigrid's ``MissionSpace``, a sample is one of the table's texts.
    """

    def __init__(self, instructions: Sequence[Instruction], seed: int | np.random.Generator | None = None):
        self.instructions = tuple(instructions)
        self._row = {i.text: k for k, i in enumerate(self.instructions)}
        super().__init__(dtype=str, seed=seed)

    def sample(self, mask: Any = None, probability: Any = None) -> str:
        if mask is not None or probability is not None:
            raise NotImplementedError("InstructionSpace.sample takes no mask or probability")
        return self.instructions[int(self.np_random.integers(len(self.instructions)))].text

    def contains(self, x: Any) -> bool:
        return isinstance(x, str) and x in self._row

    def lookup(self, text: str) -> Instruction:
        return self.instructions[self._row[text]]

    def row(self, text: str) -> int:
        """The text's row in the table."""
        if text not in self._row:
            raise ValueError(f"{text!r} is not one of this space's {len(self.instructions)} instruction texts")
        return self._row[text]

    @property
    def is_np_flattenable(self) -> bool:
        return False

    def __repr__(self) -> str:
        return f"InstructionSpace({len(self.instructions)} instructions)"

    def __eq__(self, other: Any) -> bool:
        return isinstance(other, InstructionSpace) and self.instructions == other.instructions


class InstructionRows(Sequence):
    """A vector of envs' instructions, read live from their rows in shared memory.

    gymnasium's ``AsyncVectorEnv`` reads its shared memory once and hands out that reading after every step, so
    the reading must be a view, as it is for numpy observations. A copy of it (``copy.deepcopy``, which
    ``AsyncVectorEnv`` makes unless ``copy=False``, or a pickle) is the tuple of texts ``SyncVectorEnv`` gives.
    """

    def __init__(self, texts: tuple[str, ...], rows: np.ndarray):
        self._texts, self._rows = texts, rows

    def __len__(self) -> int:
        return len(self._rows)

    def __getitem__(self, k):
        return tuple(self)[k] if isinstance(k, slice) else self._texts[int(self._rows[k])]

    def __eq__(self, other: Any) -> bool:
        return tuple(self) == (tuple(other) if isinstance(other, InstructionRows) else other)

    __hash__ = None  # it changes under the holder, as a numpy view does

    def __deepcopy__(self, memo) -> tuple[str, ...]:
        return tuple(self)

    def __reduce__(self):
        return tuple, (tuple(self),)

    def __repr__(self) -> str:
        return f"InstructionRows({tuple(self)!r})"


# A custom space must give AsyncVectorEnv its shared memory: an instruction travels as its row in the table.
@create_shared_memory.register(InstructionSpace)
def _create_instruction_memory(space: InstructionSpace, n: int = 1, ctx=mp):
    return ctx.Array(np.dtype(np.int32).char, n)


def _rows(shared_memory) -> np.ndarray:
    return np.frombuffer(shared_memory.get_obj(), dtype=np.int32)


@read_from_shared_memory.register(InstructionSpace)
def _read_instructions(space: InstructionSpace, shared_memory, n: int = 1) -> InstructionRows:
    return InstructionRows(tuple(i.text for i in space.instructions), _rows(shared_memory)[:n])


@write_to_shared_memory.register(InstructionSpace)
def _write_instruction(space: InstructionSpace, index: int, value: str, shared_memory) -> None:
    _rows(shared_memory)[index] = space.row(value)


@create_zero_array.register(InstructionSpace)
def _first_instruction(space: InstructionSpace) -> str:
    """What a "zero" instruction is (``FrameStackObservation(padding_type="zero")`` pads with it): the first text."""
    return space.instructions[0].text
