"""A function that sends this process Ctrl-C while its ``n``-th call is under way: for the tests that an interrupt
inside a write or an update waits for it to finish."""

import os
import signal
import time


def interrupted_on_call(function, n: int):
    """(``function`` that sends SIGINT during its ``n``-th call, then runs; the list of its calls so far)."""
    calls = []

    def wrapper(*args, **kwargs):
        calls.append(1)
        if len(calls) == n:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.2)  # the interrupt is delivered here, inside the call, unless held back
        return function(*args, **kwargs)

    return wrapper, calls
