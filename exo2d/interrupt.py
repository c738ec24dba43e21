"""Ctrl-C that cannot be lost in a long loop.

Python turns Ctrl-C into a KeyboardInterrupt wherever the program happens to
be, and where that is inside a callback from C or a finaliser (Pymunk frees its
bodies through finalisers when an env resets), the exception is printed and
dropped: the command runs on. While ``handled()`` is active, Ctrl-C also sets a
flag, and the episode loops call ``check()`` every step, which raises the
KeyboardInterrupt again if it was lost. The ``exo2d`` command runs every
subcommand inside ``handled()``; training has its own handler (save, then stop).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Any, Iterator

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
