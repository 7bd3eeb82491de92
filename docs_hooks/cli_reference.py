"""A MkDocs hook: the command-line reference, generated from the commands' own parsers.

Where a page holds ``<!-- cli-reference -->``, each command's ``--help`` (argparse's
``format_help()`` of the parser its ``main`` builds, subcommands included) replaces it,
so the reference is the code's and cannot drift from it. ``mkdocs build`` runs it.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import io
import os
import sys
from pathlib import Path

MARKER = "<!-- cli-reference -->"
ROOT = Path(__file__).resolve().parents[1]

#: (section, the commands' modules), in the order of the page.
COMMANDS: list[tuple[str, list[str]]] = [
    (
        "Training and replaying",
        ["baselines.train", "baselines.enjoy", "baselines.plot", "baselines.rl_zoo"],
    ),
    ("The comparison study", ["baselines.study"]),
    ("Test suites", ["zoo.generate", "zoo.draw", "zoo.descriptors"]),
    (
        "Benchmarks (run from the clone's root folder; they are not installed)",
        [f"benchmarks.{path.stem}" for path in sorted((ROOT / "benchmarks").glob("[a-z]*.py"))],
    ),
]


def entry(module: str):
    """The module that ``python -m module`` runs (a package's ``__main__``)."""
    found = importlib.import_module(module)
    if hasattr(found, "__path__"):
        found = importlib.import_module(f"{module}.__main__")
    return found


def help_text(module: str, argv: list[str]) -> str:
    """What ``python -m module *argv`` prints: its ``main(argv)`` run until argparse exits."""
    main = entry(module).main
    out = io.StringIO()
    saved = sys.argv
    sys.argv = [f"python -m {module}"]
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
            main(argv)
    except SystemExit:
        pass
    finally:
        sys.argv = saved
    text = out.getvalue().strip()
    if not text:
        raise RuntimeError(f"python -m {module} {' '.join(argv)} printed no help")
    return text


def subcommands(module: str) -> list[str]:
    """The subcommands of a module whose ``build_parser()`` has them, else none."""
    build = getattr(entry(module), "build_parser", None)
    if build is None:
        return []
    for action in build()._actions:
        if isinstance(action, argparse._SubParsersAction):
            return list(action.choices)
    return []


def block(text: str) -> str:
    return "```text\n" + text + "\n```\n"


def reference() -> str:
    os.environ["COLUMNS"] = "88"  # the same wrapping on every machine, the width of a page
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))  # the benchmarks run from the clone's root
    parts = []
    for section, commands in COMMANDS:
        parts.append(f"## {section}\n")
        for module in commands:
            parts.append(f"### `python -m {module}`\n")
            parts.append(block(help_text(module, ["--help"])))
            for name in subcommands(module):
                parts.append(f"#### `python -m {module} {name}`\n")
                parts.append(block(help_text(module, [name, "--help"])))
    return "\n".join(parts)


_cache: dict[str, str] = {}


def on_page_markdown(markdown: str, page, config, files) -> str:
    if MARKER not in markdown:
        return markdown
    if "text" not in _cache:
        _cache["text"] = reference()
    return markdown.replace(MARKER, _cache["text"])
