"""``python -m exo2d``: the command-line interface."""

import sys

try:
    from .cli import main
except KeyboardInterrupt:  # Ctrl-C while the command is still starting up
    print("exo2d: interrupted", file=sys.stderr)
    raise SystemExit(130) from None

raise SystemExit(main())
