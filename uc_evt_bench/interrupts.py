"""SIGTERM handled as an interrupt, and interrupts held back while a file that must not be cut is written.

By default SIGTERM (``kill``, a job scheduler) ends the process at once: no ``finally`` runs, so the pool's
spawned workers live on, playing episodes nobody will store. Raised as :class:`Terminated`, a
``KeyboardInterrupt``, it unwinds like Ctrl-C does and the pool is shut down.

An interrupt raised in the middle of a write that is not atomic (Minari rewrites its ``metadata.json`` in
place) would leave that file empty or half-written; :func:`interrupts_deferred` lets the write finish first.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Iterator


class Terminated(KeyboardInterrupt):
    """The process got SIGTERM."""


def _raise_terminated(signum, frame):
    raise Terminated


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """Within the block SIGTERM raises :class:`Terminated`; the previous handler is back afterwards."""
    if threading.current_thread() is not threading.main_thread():  # handlers can only be set there
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        _restore(signal.SIGTERM, previous)


@contextlib.contextmanager
def interrupts_deferred() -> Iterator[None]:
    """Ctrl-C and SIGTERM that arrive within the block take effect only once it has finished.

    The signal is then raised again under the handlers that were in place before the block, so it has
    exactly the effect it would have had a moment earlier (``KeyboardInterrupt``, :class:`Terminated`, or
    the default end of the process).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list[int] = []
    previous = {s: signal.signal(s, lambda signum, frame: held.append(signum)) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            _restore(s, handler)
        for s in dict.fromkeys(held):  # each signal once, in the order they came
            signal.raise_signal(s)


def _restore(signum: int, handler) -> None:
    """Put back a handler that ``signal.signal`` returned; None (one set outside Python, which Python cannot
    reinstall) becomes the default."""
    signal.signal(signum, signal.SIG_DFL if handler is None else handler)


def exit_code(interrupt: KeyboardInterrupt) -> int:
    """The shell's convention: 128 + the signal's number (143 for SIGTERM, 130 for Ctrl-C)."""
    return 128 + (signal.SIGTERM if isinstance(interrupt, Terminated) else signal.SIGINT)
