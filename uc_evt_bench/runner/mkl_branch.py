"""The branch MKL really runs in, read from MKL, and the check that it is the one a results file records.

A results file records ``MKL_CBWR`` from the environment (``blas_mode``), but MKL reads the variable
once, at its first call. A process whose torch computed before the variable was set (a script that runs torch
code before importing ``uc_evt_bench``) rounds with MKL's choice by CPU while the file would say COMPATIBLE,
and its episodes would not replay on another CPU. MKL answers which branch is in force only through
``mkl_serv_cbwr_get``, a symbol of the MKL that torch links into ``libtorch_cpu``, so the check holds where
that symbol is found and is skipped (``branch_in_force`` gives None) where it is not.
"""

from __future__ import annotations

import ctypes
import os
import sys
from functools import lru_cache

# mkl_cbwr_get(MKL_CBWR_BRANCH)'s answers (mkl_types.h); MKL_CBWR_STRICT is a flag on top of them.
MKL_CBWR_BRANCH = 1
MKL_CBWR_STRICT = 0x10000
BRANCHES = {1: "OFF", 2: "AUTO", 3: "COMPATIBLE", 4: "SSE2", 5: "SSE3", 6: "SSSE3", 7: "SSE4_1", 8: "SSE4_2",
            9: "AVX", 10: "AVX2", 11: "AVX512_MIC", 12: "AVX512", 13: "AVX512_MIC_E1", 14: "AVX512_E1"}


class MKLBranchMismatch(RuntimeError):
    """MKL rounds in another branch than ``MKL_CBWR`` says, so a results file would record the wrong one."""


def blas_mode() -> str | None:
    """``MKL_CBWR``, the branch MKL is told to keep to on every CPU, or None when it picks by the CPU.

    Torch's CPU matrix products run in MKL, whose kernels follow the instruction set: the shipped policy's
    actions differ in their last bits with MKL held to AVX2 or SSE4.2 from those it gives on AVX-512, and one
    such bit parts a trajectory for good. With ``MKL_CBWR=COMPATIBLE`` they were bit-identical in all three
    (docs/leaderboard.md). MKL reads the variable at its first call, so it must be set before torch computes;
    importing ``uc_evt_bench`` sets COMPATIBLE unless the variable is already set, and every episode checks
    that MKL runs the branch this names (``check_branch``).
    """
    return os.environ.get("MKL_CBWR", "").strip().upper() or None


def mkl_instructions() -> str | None:
    """``MKL_ENABLE_INSTRUCTIONS``, a cap on the instruction set MKL may use (it changes MKL's rounding as a
    CPU of that level would, unless ``MKL_CBWR=COMPATIBLE``), or None."""
    return os.environ.get("MKL_ENABLE_INSTRUCTIONS", "").strip().upper() or None


@lru_cache(maxsize=1)
def _cbwr_get(torch_dir: str):
    try:
        get = ctypes.CDLL(os.path.join(torch_dir, "lib", "libtorch_cpu.so")).mkl_serv_cbwr_get
    except (OSError, AttributeError):  # not Linux, or a torch built without MKL
        return None
    get.restype, get.argtypes = ctypes.c_int, [ctypes.c_int]
    return get


def branch_in_force() -> str | None:
    """MKL's branch, e.g. ``"COMPATIBLE"`` (``"OFF"``: chosen by the CPU, MKL_CBWR unset), or None when it
    cannot be read: torch is not imported in this process (so MKL has not started, and the variable will
    apply), or its MKL does not expose the query."""
    torch = sys.modules.get("torch")
    get = None if torch is None else _cbwr_get(os.path.dirname(torch.__file__))
    if get is None:
        return None
    code = get(MKL_CBWR_BRANCH) & ~MKL_CBWR_STRICT
    return BRANCHES.get(code, f"code {code}")


def expected_branch() -> str:
    """The branch ``MKL_CBWR`` asks for (its first word, as MKL reads it), ``"OFF"`` when it is unset."""
    return (blas_mode() or "OFF").split(",")[0].strip()


def check_branch() -> None:
    """Raise ``MKLBranchMismatch`` when MKL is in another branch than ``MKL_CBWR`` asks for."""
    in_force, asked = branch_in_force(), expected_branch()
    if in_force is None or in_force == asked:
        return
    setting = os.environ.get("MKL_CBWR", "(unset)")
    if asked not in BRANCHES.values():
        why = (f"MKL_CBWR={setting!r} names no branch MKL knows "
               f"({', '.join(v for v in BRANCHES.values() if v != 'OFF')}"
               "; COMPATIBLE is the one that replays on every x86 CPU), so MKL fell back to its own choice")
    else:
        why = (f"MKL_CBWR is {setting!r} now, but MKL reads it only once, at torch's first computation, so it was "
               "unset or different then: import uc_evt_bench (or set MKL_CBWR) before any torch code runs, and "
               "leave it unchanged afterwards")
    raise MKLBranchMismatch(f"MKL rounds in its {in_force} branch: {why}. The episode is not recorded: its file "
                            "would name a rounding mode it was not played with.")
