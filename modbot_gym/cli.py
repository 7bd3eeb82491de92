"""What every command line of the project shares: bad input is one line and exit status 2."""

from __future__ import annotations

import argparse
import sys

__all__ = ["ArgumentError", "Parser"]


class ArgumentError(SystemExit):
    """A bad command line: prints ``<prog>: error: <message>`` and exits with status 2."""

    def __init__(self, message: str, prog: str | None = None):
        print(f"{prog or _program()}: error: {message}", file=sys.stderr)
        super().__init__(2)


def _program() -> str:
    """The running command's short name: ``train`` for ``python -m baselines.train``."""
    spec = getattr(sys.modules["__main__"], "__spec__", None)
    return (spec.name if spec is not None else sys.argv[0]).rsplit(".", 1)[-1].rsplit("/", 1)[-1]


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (not argparse's usage block)."""

    def error(self, message: str):
        raise ArgumentError(message, self.prog.split()[-1].rsplit(".", 1)[-1])
