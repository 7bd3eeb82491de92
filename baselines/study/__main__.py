"""``python -m baselines.study run|status|replay|gaits|report|compare``: see
:mod:`baselines.study`.

The command line only: each subcommand's options, and the one-line errors (exit status 2)
of what the library raises; ``report`` and ``compare`` are
:mod:`baselines.study.report_commands`; how far a study has got and the estimate of its
time are :mod:`baselines.study.status`.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from baselines import study, train
from baselines.frameworks import DEFAULT_FRAMEWORKS, FRAMEWORKS
from baselines.study.database import DatabaseError, SettingsMismatch
from baselines.study.gaits import GAIT_DRAWS, gait_figure, gait_video, trace_gaits
from baselines.study.gallery import write_gallery
from baselines.study.pools import default_workers
from baselines.study.replay import AGAINST, DRAWS, NOISE_RAD, replay_study
from baselines.study.report_commands import (
    MAX_BOOTSTRAP,
    add_compare,
    add_report,
    compare,
    report,
)
from baselines.study.runner import run_study
from baselines.study.settings import StudySettings, check_study
from baselines.study.status import estimate, progress, project, projection_record
from baselines.video import VIDEO_SUFFIXES, write_video
from modbot_gym.cli import (
    ArgumentError,
    FieldError,
    Interrupted,
    ListAction,
    Parser,
    add_options,
    command,
    from_args,
    output_path,
    signal_of,
    sigterm_as_ctrl_c,
)
from modbot_gym.files import save_figure

__all__ = ["MAX_BOOTSTRAP", "build_parser", "estimate", "main", "progress"]


def _error(message: str) -> ArgumentError:
    return ArgumentError(message, "study")


def _add_db(parser: argparse.ArgumentParser) -> None:
    """The database option, the same in every subcommand."""
    parser.add_argument("--db", default="study.sqlite", help="SQLite file (study.sqlite)")


def _add_quiet(parser: argparse.ArgumentParser) -> None:
    """The progress bar's switch, the same in every subcommand that has a bar."""
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def _existing_db(args: argparse.Namespace) -> None:
    """Refuse a ``--db`` that is no file (before any work), as every subcommand but
    ``run`` (which makes the file) does."""
    if not Path(args.db).is_file():
        raise _error(f"no database {args.db}")


def build_parser() -> Parser:
    p = Parser(prog="python -m baselines.study", description=study.__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True, parser_class=Parser)
    _add_run(sub)
    status = sub.add_parser("status", help="how far a study has got, and how long the rest takes")
    _add_db(status)
    status.add_argument(
        "--workers", type=int, default=None, help="for the time to go (default: every core)"
    )
    _add_replay(sub)
    _add_gaits(sub)
    add_report(sub)
    add_compare(sub)
    return p


def _add_run(sub: argparse._SubParsersAction) -> None:
    run = sub.add_parser("run", help="run (or resume) the study into a database")
    run.add_argument(
        "--frameworks",
        nargs="+",
        action=ListAction,
        default=list(DEFAULT_FRAMEWORKS),
        metavar="NAME",
        help=f"a,b or a b, of {', '.join(FRAMEWORKS)} (default: {','.join(DEFAULT_FRAMEWORKS)})",
    )
    run.add_argument(
        "--robots",
        nargs="+",
        action=ListAction,
        default=["all"],
        metavar="NAME",
        help="a,b or a b, robots of the suite, or all (default: all)",
    )
    run.add_argument("--repetitions", type=int, default=20, help="per framework and robot (20)")
    add_options(run, StudySettings)
    _add_db(run)
    run.add_argument("--workers", type=int, help="runs at a time (default: every core)")
    run.add_argument("--backend", choices=("local", "ray"), default="local")
    run.add_argument("--address", help="Ray cluster address (default: start a local Ray)")
    _add_quiet(run)
    run.add_argument(
        "--dry-run",
        action="store_true",
        help="print the estimate of the study's time and exit, writing no database",
    )
    run.set_defaults(run_parser=run)  # whose flags name the fields of a FieldError


def _add_replay(sub: argparse._SubParsersAction) -> None:
    replay = sub.add_parser(
        "replay", help="replay every done run's learned controller, under other integrations too"
    )
    _add_db(replay)
    replay.add_argument(
        "--against",
        nargs="+",
        action=ListAction,
        default=list(AGAINST),
        metavar="INTEGRATOR:TIMESTEP",
        help=f"integrations besides each run's own (its framework's; default {','.join(AGAINST)})",
    )
    replay.add_argument(
        "--draws",
        type=int,
        default=DRAWS,
        help=f"starts perturbed ±{NOISE_RAD:g} rad per run, checkpoint and integration, "
        f"besides draw 0 from the start state (default {DRAWS})",
    )
    replay.add_argument(
        "--threads", type=int, default=1, help="MuJoCo threads of each batch of draws (default 1)"
    )
    replay.add_argument(
        "--relearn",
        action="store_true",
        help="learn again (one study run each) the runs that stored no controller",
    )
    replay.add_argument(
        "--frameworks",
        nargs="+",
        action=ListAction,
        metavar="NAME",
        help="a,b or a b: replay only these frameworks' runs (default: every run)",
    )
    _add_quiet(replay)
    replay.set_defaults(replay_parser=replay)


def _add_gaits(sub: argparse._SubParsersAction) -> None:
    gaits = sub.add_parser(
        "gaits",
        help="draw one robot's learned gaits (the core's path from perturbed starts), or "
        "with --gallery every robot's best, walking, on one page",
    )
    _add_db(gaits)
    gaits.add_argument("--robot", help="a robot of the study (needed without --gallery)")
    gaits.add_argument(
        "--gallery",
        metavar="FOLDER",
        help="render each framework's best run on every robot into FOLDER as animated "
        "WebP and write the page FOLDER.md (docs/gallery -> docs/gallery.md)",
    )
    gaits.add_argument(
        "--robots",
        nargs="+",
        action=ListAction,
        metavar="NAME",
        help="a,b or a b: the gallery's robots (default: every robot of the study)",
    )
    gaits.add_argument("--repetition", type=int, default=0, help="whose runs to draw (default 0)")
    gaits.add_argument(
        "--integration",
        metavar="INTEGRATOR:TIMESTEP",
        help="to replay under (default: each run's own, its framework's)",
    )
    gaits.add_argument(
        "--draws",
        type=int,
        default=GAIT_DRAWS,
        help=f"perturbed starts per run, besides draw 0 (default {GAIT_DRAWS})",
    )
    gaits.add_argument("--out", help="the figure, .png or .pdf (default gaits_<robot>.png)")
    gaits.add_argument(
        "--video",
        help="also render draw 0 of each framework side by side, to this .gif, .mp4 or .webp",
    )
    _add_quiet(gaits)
    gaits.set_defaults(gaits_parser=gaits)


def replay(args: argparse.Namespace) -> int:
    _existing_db(args)
    started, load = time.monotonic(), os.getloadavg()[0]
    try:
        done = replay_study(
            args.db,
            args.against,
            draws=args.draws,
            threads=args.threads,
            relearn_missing=args.relearn,
            progress=not args.quiet,
            frameworks=args.frameworks,
        )
    except FieldError as error:
        raise args.replay_parser.fail(error) from None
    except DatabaseError as exc:
        raise _error(str(exc)) from None
    runs = len(done.missing)
    left = len(done.without_controller)
    checkpoints = sum(len(evaluations) for _, evaluations in done.checkpoints)
    print(
        f"{args.db}: replayed {runs} run(s) under {', '.join(done.integrations)}"
        + (
            f", {checkpoints} checkpoint(s) of {len(done.checkpoints)} run(s) under {done.label}"
            if checkpoints
            else ""
        )
        + (
            f"; {left} done run(s) stored no controller (--relearn learns them again)"
            if left and not args.relearn
            else ""
        )
        + f"; took {train.duration(time.monotonic() - started)}, load average {load:.2f} "
        f"at the start and {os.getloadavg()[0]:.2f} at the end ({os.cpu_count()} cores)"
    )
    return 0


def gallery(args: argparse.Namespace) -> int:
    if not args.gallery.strip():
        raise _error(f"--gallery {args.gallery!r} names no folder")
    folder = Path(args.gallery)
    if folder.is_symlink():
        raise _error(f"--gallery: {folder} is a symbolic link: not written through")
    if folder.exists() and not folder.is_dir():
        raise _error(f"--gallery {folder} is a file, not a folder")
    _existing_db(args)
    try:
        page = write_gallery(args.db, folder, args.robots, progress=not args.quiet)
    except DatabaseError as exc:
        raise _error(str(exc)) from None
    except OSError as exc:
        raise _error(f"--gallery {folder}: {exc.strerror or exc}") from None
    print(f"gallery: {page}, {len(list(folder.glob('*.webp')))} clips in {folder}")
    return 0


def gaits(args: argparse.Namespace) -> int:
    if args.gallery is not None:
        return gallery(args)
    if args.robot is None:
        raise _error("gaits needs --robot NAME, or --gallery FOLDER")
    out = Path(args.out if args.out is not None else f"gaits_{args.robot}.png")
    if out.is_dir():
        raise _error(f"--out {out} is a folder, not a file")
    if args.video is not None and Path(args.video).suffix.lower() not in VIDEO_SUFFIXES:
        raise _error(f"--video must end in .gif, .mp4 or .webp, got {args.video!r}")
    for flag, path in (("--out", out), ("--video", args.video)):
        if path is not None and any(p.exists() and not p.is_dir() for p in Path(path).parents):
            raise _error(f"{flag} {path}: a folder on its way is a file")
        if path is not None:
            output_path(flag, path)
    _existing_db(args)
    try:
        traced, _ = trace_gaits(args.db, args.robot, args.repetition, args.integration, args.draws)
    except FieldError as error:
        raise args.gaits_parser.fail(error) from None
    except DatabaseError as exc:
        raise _error(str(exc)) from None
    try:
        save_figure(gait_figure(traced), out, dpi=120)
    except (OSError, ValueError) as exc:
        raise _error(f"--out {out}: {getattr(exc, 'strerror', None) or exc}") from None
    if args.video is not None:
        frames, fps = gait_video(traced, progress=not args.quiet)
        try:
            write_video(frames, args.video, fps)
        except OSError as exc:
            raise _error(f"--video {args.video}: {exc.strerror or exc}") from None
    for gait in traced:
        diverged = int(gait.trace.diverged.sum())
        print(
            f"{gait.framework}/{args.robot}/{args.repetition}: best in learning "
            f"{gait.best_cm_s:.2f} cm/s, replayed {gait.replayed_cm_s:.2f} ({args.draws} "
            f"perturbed draws under {gait.integration}"
            + (f", {diverged} diverged)" if diverged else ")")
        )
    print(f"gaits: {out}" + (f", {args.video}" if args.video else ""))
    return 0


def status(args: argparse.Namespace) -> int:
    _existing_db(args)
    if args.workers is not None and args.workers < 1:
        raise _error(f"--workers must be >= 1, got {args.workers}")
    try:
        print(progress(args.db, args.workers or default_workers()))
    except DatabaseError as exc:
        raise _error(str(exc)) from None
    return 0


def run(args: argparse.Namespace) -> int:
    parser = args.run_parser
    settings = from_args(StudySettings, args, parser)
    backend = {"workers": args.workers, "backend": args.backend, "address": args.address}
    try:
        frameworks, robots = check_study(
            args.frameworks, args.robots, args.repetitions, settings, **backend
        )
        with sigterm_as_ctrl_c():
            seconds = project(frameworks, robots, args.repetitions, settings)
            shown = estimate(frameworks, robots, args.repetitions, args.workers, settings, seconds)
            print(shown, flush=True)
            if args.dry_run:
                return 0
            summary = run_study(
                args.db,
                frameworks,
                robots,
                args.repetitions,
                settings,
                **backend,
                progress=not args.quiet,
                projection=projection_record(seconds, robots, args.repetitions, args.workers),
            )
    except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM: the runs done are in the database
        raise Interrupted(
            f"interrupted: every run done is kept in {args.db}, those in flight are released "
            "(`study status` says how far it got; the same command resumes)",
            signal_of(exc),
            "study",
        ) from None
    except FieldError as error:
        raise parser.fail(error) from None
    except (SettingsMismatch, DatabaseError) as exc:
        raise _error(str(exc)) from None
    except ConnectionError as exc:  # Ray's, for a cluster it cannot reach
        raise _error(f"--address {args.address}: {exc}") from None
    done = summary.done_before + summary.done_now + summary.done_elsewhere
    elsewhere = f", {summary.done_elsewhere} by another driver" if summary.done_elsewhere else ""
    print(
        f"{args.db}: {done} of {summary.planned} runs done "
        f"({summary.done_now} now{elsewhere}), {summary.failed} failed"
        + ("; run the same command again to redo them" if summary.failed else "")
    )
    return 1 if summary.failed else 0


#: Each subcommand's handler: its exit status, or an ArgumentError (one line, status 2).
COMMANDS = {
    "run": run,
    "status": status,
    "replay": replay,
    "gaits": gaits,
    "report": report,
    "compare": compare,
}


@command
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return COMMANDS[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
