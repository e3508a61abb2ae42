"""Asynchronous goal service: the aligner reasons in a background thread, control never waits.

The paper reasons at 1-2 Hz while control runs at 50 Hz (appendix, real-world
deployment); the policy reads :meth:`GoalService.latest` every step and gets
the newest accepted goal at once. A newer instruction replaces one still
waiting; the answer to an instruction superseded while it was being worked on
is dropped, so an old slow answer never overwrites a newer wish. One worker
thread serves the service's whole life (``reset`` starts a new episode on it),
so a backend is never called from two threads at once.
"""

from __future__ import annotations

import threading

from uc_evt_bench.geometry import Box
from uc_evt_bench.hievt.goal import AlignedGoal


class GoalService:
    """Runs ``aligner.align`` off the control thread and serves the latest accepted goal."""

    def __init__(self, aligner, initial: AlignedGoal | None = None):
        self._aligner = aligner
        self._goal = initial
        self._last: AlignedGoal | None = None
        self._pending: tuple[int, str, Box | None] | None = None
        self._seq = 0  # the newest instruction's ticket; an answer to an older one is dropped
        self._reasons: list[str] = []
        self._cond = threading.Condition()
        self._closed = False
        self._busy = False
        self._thread = threading.Thread(target=self._loop, name="hievt-goal-service", daemon=True)
        self._thread.start()

    def submit(self, instruction: str, current_bbox: Box | None = None) -> int:
        """Queue an instruction; returns its ticket at once. None box: apply it to the current goal."""
        with self._cond:
            self._refuse_if_closed()
            if current_bbox is None and self._goal is not None:
                current_bbox = self._goal.bbox
            self._seq += 1
            self._pending = (self._seq, instruction, current_bbox)
            self._cond.notify()
            return self._seq

    def latest(self) -> AlignedGoal | None:
        """The newest accepted goal (never blocks)."""
        return self._goal

    def last_result(self) -> AlignedGoal | None:
        """The newest answer, accepted or not, for logs and UIs."""
        return self._last

    @property
    def reasons(self) -> tuple[str, ...]:
        """Why instructions were not applied, oldest first (the last 100)."""
        with self._cond:
            return tuple(self._reasons)

    @property
    def busy(self) -> bool:
        """True while an instruction is waiting or being worked on."""
        with self._cond:
            return self._busy or self._pending is not None

    def wait_idle(self, timeout_s: float | None = None) -> bool:
        """Block until all submitted instructions are answered (for tests and scripts, never the control loop)."""
        with self._cond:
            return self._cond.wait_for(lambda: not self._busy and self._pending is None, timeout_s)

    def reset(self, initial: AlignedGoal | None = None) -> None:
        """A new episode: ``initial`` is the goal, a waiting instruction is forgotten and the answer to one in
        flight is dropped when it comes (it belongs to the episode before)."""
        with self._cond:
            self._refuse_if_closed()
            self._goal, self._last, self._pending = initial, None, None
            self._seq += 1  # a ticket no instruction holds: the answer in flight no longer matches
            self._cond.notify_all()

    def _refuse_if_closed(self) -> None:
        """Called with the lock held: a closed service has no worker to answer."""
        if self._closed:
            raise RuntimeError("the goal service is closed")

    def close(self) -> None:
        """Stop the worker; an answer in flight is dropped."""
        with self._cond:
            self._closed = True
            self._cond.notify_all()
        self._thread.join(timeout=1.0)

    def __enter__(self) -> "GoalService":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _loop(self) -> None:
        while True:
            with self._cond:
                self._cond.wait_for(lambda: self._pending is not None or self._closed)
                if self._closed:
                    return
                seq, instruction, box = self._pending
                self._pending, self._busy = None, True
            reason = "aligner returned no answer"  # a custom aligner's None, which would otherwise end the thread
            try:
                result = self._aligner.align(instruction, box)
            except Exception as exc:  # align() does not raise; this guards a custom aligner
                result = None
                reason = f"aligner failed: {type(exc).__name__}: {exc}"
            with self._cond:
                self._busy = False
                if result is None:
                    self._note(f"{instruction[:60]!r}: {reason}")
                elif seq != self._seq:
                    self._note(f"{instruction[:60]!r}: superseded by a newer instruction or a reset")
                else:
                    self._last = result
                    if result.accepted:
                        self._goal = result
                    else:
                        self._note(f"{instruction[:60]!r}: {result.reason}")
                self._cond.notify_all()

    def _note(self, reason: str) -> None:
        self._reasons.append(reason)
        del self._reasons[:-100]
