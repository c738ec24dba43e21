"""The ``exo2d`` command: a thin layer over the library's functions.

Every subcommand imports what it needs when it runs, so ``exo2d --help`` stays
fast and never imports torch, Stable-Baselines3 or scikit-learn. A problem with
the user's input ends with a one-line message on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import sys
from typing import List, Optional

from . import __version__


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not value > 0 or value != value or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def _cmd_render(args: argparse.Namespace) -> int:
    from .rollout import render_gif

    episode = render_gif(args.policy, args.out, seconds=args.seconds, seed=args.seed)
    end = "fell" if episode.terminated else "did not fall"
    seconds = episode.infos[-1]["time"] if episode.infos else 0.0
    print(f"wrote {args.out}: {len(episode.frames)} frames, {seconds:.1f} s, "
          f"distance {episode.distance:+.2f} m, return {episode.total_reward:.1f}, {end}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``exo2d`` command."""
    parser = argparse.ArgumentParser(
        prog="exo2d",
        description="Teach biped / exoskeleton gait control with reinforcement learning.",
    )
    parser.add_argument("--version", action="version", version=f"exo2d {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    render = sub.add_parser("render", help="roll a policy out and write a GIF",
                            description="Roll a policy out in exo2d/Exo2D-v0 and write a GIF of it.")
    render.add_argument("policy", metavar="POLICY", help="'random' or 'zero'")
    render.add_argument("--out", default="walk.gif", help="GIF to write (default: walk.gif)")
    render.add_argument("--seconds", type=_positive_float, default=10.0, help="simulated seconds (default: 10)")
    render.add_argument("--seed", type=int, default=0, help="seed of the reset and of the random policy (default: 0)")
    render.set_defaults(func=_cmd_render)
    return parser


def main(argv: Optional[List[str]] = None) -> int:
    """Run the ``exo2d`` command with ``argv`` (default: ``sys.argv[1:]``) and return the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("exo2d: interrupted", file=sys.stderr)
        return 130
    except (ValueError, OSError) as exc:  # Exo2DError is a ValueError
        message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"exo2d: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
