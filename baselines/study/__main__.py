"""``python -m baselines.study run|report``: see :mod:`baselines.study`."""

from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path

import modbot_gym
from baselines import study, train
from baselines.study.database import DatabaseError, SettingsMismatch
from baselines.study.report import write_report
from baselines.study.runner import (
    DEFAULT_FRAMEWORKS,
    FRAMEWORKS,
    StudySettings,
    default_workers,
    run_study,
    train_config,
)
from modbot_gym.model import DEFAULT_PHYSICS, PHYSICS_PRESETS


class StudyError(SystemExit):
    """A bad command line or database: a one-line message and exit status 2."""

    def __init__(self, message: str):
        print(f"study: error: {message}", file=sys.stderr)
        super().__init__(2)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, not argparse's usage block
        raise StudyError(message)


def _names(text: str) -> list[str]:
    """Comma-separated names; ``all`` is every robot of the suite."""
    if text.strip() == "all":
        return list(modbot_gym.SUITE)
    return [name.strip() for name in text.split(",") if name.strip()]


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="python -m baselines.study", description=study.__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    run = sub.add_parser("run", help="run (or resume) the study into a database")
    run.add_argument(
        "--frameworks",
        type=_names,
        default=",".join(DEFAULT_FRAMEWORKS),
        help=f"comma-separated, of {', '.join(FRAMEWORKS)} (default: %(default)s)",
    )
    run.add_argument(
        "--robots",
        type=_names,
        default="all",
        help="comma-separated suite robots, or all (default: all 20)",
    )
    run.add_argument(
        "--suite", help="a folder of body specs (zoo.generate's output) instead of the paper's 20"
    )
    run.add_argument("--repetitions", type=int, default=20, help="per framework and robot (20)")
    run.add_argument("--evaluations", type=int, default=1000, help="episodes per run (1000)")
    run.add_argument(
        "--physics", default=DEFAULT_PHYSICS, help=f"one of {', '.join(PHYSICS_PRESETS)}"
    )
    run.add_argument(
        "--max-episode-steps",
        type=int,
        default=StudySettings().max_episode_steps,
        help="control steps per evaluation (default 150 = 30 s; fewer for smoke tests only)",
    )
    run.add_argument(
        "--env-kwargs",
        nargs="+",
        default=[],
        metavar="KEY:VALUE",
        help="environment arguments of every run, as train's (recorded in the settings)",
    )
    run.add_argument("--db", default="study.sqlite", help="SQLite file (study.sqlite)")
    run.add_argument("--workers", type=int, help="runs at a time (default: every core)")
    run.add_argument("--backend", choices=("local", "ray"), default="local")
    run.add_argument("--address", help="Ray cluster address (default: start a local Ray)")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    report = sub.add_parser("report", help="write figures, tables and report.md")
    report.add_argument("--db", default="study.sqlite", help="SQLite file (study.sqlite)")
    report.add_argument("--out", default="report", help="folder (report)")
    report.add_argument("--bootstrap", type=int, default=2000, help="bootstrap resamples")
    report.add_argument("--seed", type=int, default=0, help="the bootstrap's seed")
    return p


def _check_run(args: argparse.Namespace) -> None:
    unknown = [f for f in args.frameworks if f not in FRAMEWORKS]
    if unknown or not args.frameworks:
        raise StudyError(f"unknown --frameworks {unknown}; choose from {', '.join(FRAMEWORKS)}")
    names = list(modbot_gym.SUITE)
    if args.suite is not None:
        try:
            names = list(modbot_gym.load_suite(args.suite))
        except (FileNotFoundError, ValueError) as exc:
            raise StudyError(f"--suite: {exc}") from None
        args.suite = str(Path(args.suite).resolve())
        if args.robots == list(modbot_gym.SUITE):  # "all": every body of the suite
            args.robots = names
    unknown = [r for r in args.robots if r not in names]
    if unknown or not args.robots:
        raise StudyError(f"unknown --robots {unknown}; choose from {', '.join(names)}")
    if len(set(args.frameworks)) < len(args.frameworks) or len(set(args.robots)) < len(args.robots):
        raise StudyError("--frameworks and --robots must not repeat a name")
    if args.physics not in PHYSICS_PRESETS:
        choices = ", ".join(PHYSICS_PRESETS)
        raise StudyError(f"unknown --physics {args.physics!r}; choose one of {choices}")
    for name in ("repetitions", "evaluations", "max_episode_steps", "workers"):
        value = getattr(args, name)
        if value is not None and value < 1:
            raise StudyError(f"--{name.replace('_', '-')} must be >= 1, got {value}")
    if args.address and args.backend != "ray":
        raise StudyError("--address needs --backend ray")
    if args.backend == "ray" and importlib.util.find_spec("ray") is None:
        raise StudyError("--backend ray needs Ray: pip install ray (or '.[ray]' in the clone)")


def estimate(args: argparse.Namespace, settings: StudySettings) -> str:
    """The study's estimated wall time, from one timed control step per robot."""
    runs = len(args.frameworks) * args.repetitions
    steps = settings.evaluations * settings.max_episode_steps
    seconds = sum(
        train.time_control_step(train_config(args.frameworks[0], robot, 0, settings))
        for robot in args.robots
    )
    workers = args.workers or default_workers()
    total = seconds * steps * runs / workers
    return (
        f"estimated wall time: {train.duration(total)} for "
        f"{runs * len(args.robots)} runs on {workers} workers, if none is done yet "
        "(simulation only, from one timed control step per robot)"
    )


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.command == "report":
        if not Path(args.db).is_file():
            raise StudyError(f"no database {args.db}")
        if args.bootstrap < 1:
            raise StudyError(f"--bootstrap must be >= 1 resample, got {args.bootstrap}")
        if args.seed < 0:
            raise StudyError(f"--seed must be >= 0, got {args.seed}")
        if Path(args.out).exists() and not Path(args.out).is_dir():
            raise StudyError(f"--out {args.out} is a file, not a folder")
        try:
            report = write_report(args.db, args.out, n_boot=args.bootstrap, seed=args.seed)
        except (ValueError, DatabaseError) as exc:
            raise StudyError(str(exc)) from None
        except OSError as exc:
            raise StudyError(f"--out {args.out}: {exc.strerror or exc}") from None
        print(f"report: {report}")
        return 0
    _check_run(args)
    settings = StudySettings(
        args.evaluations, args.physics, args.max_episode_steps, args.suite, tuple(args.env_kwargs)
    )
    print(estimate(args, settings), flush=True)
    try:
        summary = run_study(
            args.db,
            args.frameworks,
            args.robots,
            args.repetitions,
            settings,
            workers=args.workers,
            backend=args.backend,
            address=args.address,
            progress=not args.quiet,
        )
    except (SettingsMismatch, DatabaseError) as exc:
        raise StudyError(str(exc)) from None
    except ConnectionError as exc:  # Ray's, for a cluster it cannot reach
        raise StudyError(f"--address {args.address}: {exc}") from None
    done = summary.done_before + summary.done_now + summary.done_elsewhere
    elsewhere = f", {summary.done_elsewhere} by another driver" if summary.done_elsewhere else ""
    print(
        f"{args.db}: {done} of {summary.planned} runs done "
        f"({summary.done_now} now{elsewhere}), {summary.failed} failed"
        + ("; run the same command again to redo them" if summary.failed else "")
    )
    return 1 if summary.failed else 0


if __name__ == "__main__":
    sys.exit(main())
