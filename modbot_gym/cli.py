"""What every command line of the project shares: bad input is one line and exit status 2."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["IMAGE_SUFFIXES", "ArgumentError", "Parser", "image_path"]

#: What an image written by a command may end in: formats matplotlib writes by itself.
IMAGE_SUFFIXES = frozenset({".png", ".pdf", ".svg", ".jpg", ".jpeg", ".eps", ".ps", ".tif"})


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


def image_path(flag: str, value: str | Path) -> Path:
    """``value`` as the path of an image to write, or one line naming ``flag``."""
    path = Path(value)
    if path.suffix.lower() not in IMAGE_SUFFIXES:
        shown = ", ".join(sorted(IMAGE_SUFFIXES))
        raise ArgumentError(f"{flag} {value} must end in one of {shown}")
    if path.is_dir():
        raise ArgumentError(f"{flag} {value} is a folder, not an image file")
    return path
