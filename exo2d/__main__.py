"""``python -m exo2d``: the command-line interface."""

import signal
import sys

if hasattr(signal, "pthread_sigmask"):  # a parent that had Ctrl-C blocked passes the block on: lift it
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})

try:
    from .cli import main
except KeyboardInterrupt:  # Ctrl-C while the command is still starting up
    print("exo2d: interrupted", file=sys.stderr)
    raise SystemExit(130) from None

raise SystemExit(main())
