"""Running the ``exo2d`` command from a test.

``exo2d_cli`` runs ``exo2d.cli.main`` in the test's own process, its output captured, and returns what
``subprocess.run(..., capture_output=True, text=True)`` would: the exit status, stdout and stderr. It is the
same code path as the console script (argument parsing, our one-line errors, the exit status) without paying
for a new interpreter and a fresh import of torch and Stable-Baselines3 (about 3.6 s a call on 2 cores) in
each of the suite's many CLI calls. A programming error is not turned into an exit status here: it raises,
with its traceback, and fails the test.

Tests whose point is the process itself still start one (``subprocess``): what ``import exo2d`` and
``--help`` pull in, Ctrl-C and SIGTERM, the installed wheel.
"""

from __future__ import annotations

import contextlib
import io
import subprocess
import sys


def exo2d_cli(*args: str) -> subprocess.CompletedProcess:
    """``exo2d ARGS...`` in this process; returns its exit status and captured stdout and stderr."""
    from exo2d.cli import main

    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        try:
            status = main(list(args))
        except SystemExit as exc:  # argparse's usage errors (status 2) and --help/--version (0)
            status = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
            if isinstance(exc.code, str):
                print(exc.code, file=sys.stderr)
    return subprocess.CompletedProcess(["exo2d", *args], status or 0, stdout.getvalue(), stderr.getvalue())
