"""The ``a2`` command. Each subcommand lives in its own module, which provides
``add_arguments(parser)`` and ``run(args) -> int``; this file only wires them up.

Only the chosen subcommand's module is imported, so ``a2 render`` never pays for
torch and a broken optional module cannot take the other commands down."""

from __future__ import annotations

import argparse
import importlib
import sys

from a2 import numerics
from a2.errors import UsageError

SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "train": ("a2.cli.train", "train one agent on one task and write progress.csv"),
    "render": ("a2.render", "write PNG snapshots of a solved episode of a task"),
    "ceiling": ("a2.cli.ceiling", "success shares of the scripted solver and of random play"),
    "status": ("a2.cli.status", "one table of every run under a results folder: finished, running, resumable"),
    "verify": ("a2.cli.verify", "re-train a committed run's first epochs and compare them with its rows"),
    "fingerprint": ("a2.cli.fingerprint", "a few training steps of every agent as digests: does this CPU "
                                          "compute what another did?"),
}


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser; with ``command`` given, only that subcommand gets its full arguments."""
    parser = argparse.ArgumentParser(
        prog="a2", description="Reproduce A2: train agents, render tasks, measure solver ceilings, "
                               "list the state of runs.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module, help_text) in SUBCOMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(_module=module)
        if name == command:
            importlib.import_module(module).add_arguments(p)
    return parser


COMPUTING = ("train", "fingerprint")
"""The commands whose numbers depend on the numerics: they stop when the pinning cannot hold."""


def _pin(command: str | None) -> None:
    """Pin the numerics before any module that loads torch or numpy (``a2/numerics.py`` says
    why), for every command; only ``COMPUTING`` ones stop where it cannot take effect (numpy
    loaded first in this process, a CPU without AVX2): ``a2 status`` or ``a2 render`` called
    from a notebook computes nothing that the numerics change. ``a2 verify`` passes the run's
    own numerics to its retraining, which checks them itself."""
    try:
        numerics.pin()
    except numerics.NumericsError:
        if command in COMPUTING:
            raise


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    try:
        _pin(command)
        args = build_parser(command if command in SUBCOMMANDS else None).parse_args(argv)
        return int(importlib.import_module(args._module).run(args) or 0)
    except (UsageError, numerics.NumericsError) as err:  # raised outside a subcommand's own handling (e.g. A2_TASK_MODULES)
        print(f"{'a2 ' + command if command else 'a2'}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        # a subcommand that cares (a2 train) says more itself; the rest only needs no traceback
        print(f"{'a2 ' + command if command else 'a2'}: interrupted (Ctrl-C)", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
