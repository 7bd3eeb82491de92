"""``python -m baselines.study report|compare``: the options and one-line errors (exit
status 2) of the two subcommands that judge a study's runs, ``report``
(:func:`baselines.study.report.write_report`) and ``compare``
(:func:`baselines.study.report.compare_studies`). Both import the report's modules
(matplotlib, scipy) only when they run, so ``--help`` stays fast.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from baselines.study.database import DatabaseError
from modbot_gym.cli import ArgumentError, output_path

__all__ = ["MAX_BOOTSTRAP", "add_compare", "add_report", "compare", "report"]

#: The most bootstrap resamples of a report (the default is 2000): a bound on its time.
MAX_BOOTSTRAP = 1_000_000
#: The file compare writes (``.md`` and ``.csv``) into its ``--out``.
COMPARED = "verdicts_compared"


def _error(message: str) -> ArgumentError:
    return ArgumentError(message, "study")


def _add_resamples(parser: argparse.ArgumentParser) -> None:
    """The bootstrap's options, the same in ``report`` and ``compare``."""
    parser.add_argument("--bootstrap", type=int, default=2000, help="bootstrap resamples")
    parser.add_argument("--seed", type=int, default=0, help="the bootstrap's seed")


def add_report(sub: argparse._SubParsersAction) -> None:
    """The ``report`` subcommand's parser."""
    report = sub.add_parser("report", help="write figures, tables and report.md")
    report.add_argument("--db", default="study.sqlite", help="SQLite file (study.sqlite)")
    report.add_argument("--out", default="report", help="folder (report)")
    _add_resamples(report)


def add_compare(sub: argparse._SubParsersAction) -> None:
    """The ``compare`` subcommand's parser."""
    compare = sub.add_parser(
        "compare",
        help="the paper's claims judged in two or more studies side by side: for each, on "
        "the paper's measure and on its honest score",
    )
    compare.add_argument(
        "--db",
        action="append",
        required=True,
        metavar="SQLITE",
        help="a study database; give two or more, in the table's order",
    )
    compare.add_argument(
        "--label",
        action="append",
        metavar="NAME",
        help="each --db's name in the table, in the same order (default: the file's stem)",
    )
    compare.add_argument(
        "--out", default="compared", help=f"folder of {COMPARED}.md and .csv (compared)"
    )
    _add_resamples(compare)


def _check_resamples_and_out(args: argparse.Namespace, written: str) -> None:
    """Refuse bad ``--bootstrap``, ``--seed`` and ``--out`` (a folder that will hold
    ``written``) before any work."""
    if not 1 <= args.bootstrap <= MAX_BOOTSTRAP:
        raise _error(f"--bootstrap must be in [1, {MAX_BOOTSTRAP}] resamples, got {args.bootstrap}")
    if args.seed < 0:
        raise _error(f"--seed must be >= 0, got {args.seed}")
    if not args.out.strip():
        raise _error(f"--out {args.out!r} names no folder")
    if Path(args.out).is_symlink():
        raise _error(f"--out: {args.out} is a symbolic link: not written through")
    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise _error(f"--out {args.out} is a file, not a folder")
    output_path("--out", Path(args.out) / written)


def report(args: argparse.Namespace) -> int:
    """``study report``: the report of one study into ``--out``."""
    if not Path(args.db).is_file():
        raise _error(f"no database {args.db}")
    _check_resamples_and_out(args, "report.md")
    from baselines.study.report import write_report  # matplotlib and scipy: when asked

    try:
        written = write_report(args.db, args.out, n_boot=args.bootstrap, seed=args.seed)
    except (ValueError, DatabaseError) as exc:
        raise _error(str(exc)) from None
    except OSError as exc:
        raise _error(f"--out {args.out}: {exc.strerror or exc}") from None
    print(f"report: {written}")
    return 0


def _labels(args: argparse.Namespace) -> list[str]:
    """Each ``--db``'s label: its ``--label``, or without any the file's stem."""
    labels = args.label or [Path(db).stem for db in args.db]
    if len(labels) != len(args.db):
        raise _error(
            f"--label: give one for every --db or none, got {len(labels)} for {len(args.db)}"
        )
    for name in labels:
        if not name.strip() or "|" in name or "\n" in name:
            raise _error(f"--label {name!r}: a name of one line, without '|', is needed")
    twice = sorted({name for name in labels if labels.count(name) > 1})
    if twice:
        raise _error(f"--label: two studies named {twice[0]!r} (name them with --label)")
    return labels


def compare(args: argparse.Namespace) -> int:
    """``study compare``: the verdicts of two or more studies side by side, written as
    ``verdicts_compared.md`` and ``.csv`` into ``--out``, and with the answer in a few
    lines above the table (which claims hold in which study and reading, and where the
    studies differ) as ``verdicts_compared_summary.md``, which is printed."""
    if len(args.db) < 2:
        raise _error(f"compare needs two or more --db, got {len(args.db)}")
    for db in args.db:
        if not Path(db).is_file():
            raise _error(f"no database {db}")
    labels = _labels(args)
    _check_resamples_and_out(args, f"{COMPARED}.md")
    from baselines.study.report.compare import compare_verdicts, summary  # scipy: when asked
    from baselines.study.report.tables import Folder
    from modbot_gym.files import write_file

    dbs = dict(zip(labels, args.db))
    try:
        table, outcomes = compare_verdicts(dbs, n_boot=args.bootstrap, seed=args.seed)
    except (ValueError, DatabaseError) as exc:
        raise _error(str(exc)) from None
    text = summary(outcomes) + "\n" + table.markdown()
    try:
        Folder(Path(args.out)).table(table)
        write_file(Path(args.out) / f"{COMPARED}_summary.md", text)
    except OSError as exc:
        raise _error(f"--out {args.out}: {exc.strerror or exc}") from None
    print(text, end="")
    return 0
