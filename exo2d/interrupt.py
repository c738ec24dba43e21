"""Ctrl-C that cannot be lost in a long loop.

Python turns Ctrl-C into a KeyboardInterrupt wherever the program happens to
be, and where that is inside a callback from C or a finaliser (Pymunk frees its
bodies through finalisers when an env resets), the exception is printed and
dropped: the command runs on. While ``handled()`` is active, Ctrl-C also sets a
flag, and the episode loops call ``check()`` every step, which raises the
KeyboardInterrupt again if it was lost. The ``exo2d`` command runs every
subcommand inside ``handled()``; training and distillation use ``stop_on_signal``
(the first Ctrl-C or SIGTERM: save, then stop).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Any, Iterator, Optional

_requested = False


def _request(signum: int, frame: Any) -> None:
    global _requested
    _requested = True
    raise KeyboardInterrupt


def check() -> None:
    """Raise KeyboardInterrupt if Ctrl-C was pressed while ``handled()`` is active (a no-op otherwise)."""
    if _requested:
        raise KeyboardInterrupt


@contextlib.contextmanager
def handled() -> Iterator[None]:
    """Within this block, a Ctrl-C is remembered until ``check()`` or the block's end (main thread only)."""
    global _requested
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, _request)
    _requested = False
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        _requested = False


class StopRequest:
    """What ``stop_on_signal`` sets: a long loop checks ``requested`` every step, then saves and stops."""

    def __init__(self) -> None:
        self.requested = False


@contextlib.contextmanager
def stop_on_signal(request: Optional[StopRequest] = None) -> Iterator[StopRequest]:
    """Within this block, the first Ctrl-C or SIGTERM (a ``kill``, a job's time limit) sets ``request.requested``
    and a second one raises KeyboardInterrupt (main thread only; elsewhere nothing is installed).

    A KeyboardInterrupt raised wherever the signal lands can be lost: Pymunk runs
    Python callbacks from C (the contact readout), and an exception there is
    printed and dropped. A flag checked every step cannot be.
    """
    request = request if request is not None else StopRequest()
    if threading.current_thread() is not threading.main_thread():  # signal handlers live in the main thread
        yield request
        return

    def ask_to_stop(signum: int, frame: Any) -> None:
        if request.requested:
            raise KeyboardInterrupt
        request.requested = True

    previous = {signum: signal.signal(signum, ask_to_stop) for signum in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield request
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
