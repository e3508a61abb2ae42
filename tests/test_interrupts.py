"""Interrupts held back over a write, and SIGTERM raised as an interrupt: real signals sent to this process."""

import os
import signal
import time

import pytest

from uc_evt_bench.interrupts import Terminated, exit_code, interrupts_deferred, sigterm_as_interrupt


def _send(signum: int) -> None:
    os.kill(os.getpid(), signum)
    time.sleep(0.05)  # Python runs the handler at its next check, well within this


def test_ctrl_c_within_the_block_is_raised_once_the_block_has_finished(python_sigint):
    finished, before = [], signal.getsignal(signal.SIGINT)
    with pytest.raises(KeyboardInterrupt) as raised:
        with interrupts_deferred():
            _send(signal.SIGINT)
            finished.append("after the signal")
    assert finished == ["after the signal"]
    assert type(raised.value) is KeyboardInterrupt and exit_code(raised.value) == 130
    assert signal.getsignal(signal.SIGINT) is before


def test_sigterm_within_the_block_is_raised_afterwards_under_the_handler_before_it():
    finished, before = [], signal.getsignal(signal.SIGTERM)  # SIG_DFL, or what an earlier test (ray) set
    with sigterm_as_interrupt():
        with pytest.raises(Terminated) as raised:
            with interrupts_deferred():
                _send(signal.SIGTERM)
                _send(signal.SIGTERM)  # twice: it is still raised once
                finished.append("after the signals")
        assert finished == ["after the signals"] and exit_code(raised.value) == 143
    assert signal.getsignal(signal.SIGTERM) is before


def test_a_block_without_a_signal_raises_nothing_and_leaves_the_handlers_as_they_were():
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with interrupts_deferred():
        pass
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


def test_sigterm_outside_a_deferred_block_is_raised_at_once():
    reached = []
    with sigterm_as_interrupt(), pytest.raises(Terminated):
        _send(signal.SIGTERM)
        reached.append("after the signal")
    assert reached == []
