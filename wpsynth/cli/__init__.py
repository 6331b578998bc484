"""Command-line interface: ``wpsynth robot|solve|verify|plot|build|ls|plan|view|export|...``."""

from __future__ import annotations

import argparse
import os
import sys

from ..errors import WpsynthError
from . import files, plan, robot, solve

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``wpsynth``: each command module adds its commands."""
    p = argparse.ArgumentParser(prog="wpsynth", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    for module in (robot, solve, plan, files):
        module.add_parsers(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``wpsynth`` console script and ``python -m wpsynth``."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except WpsynthError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head` and closed: not an error
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
