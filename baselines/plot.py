"""Plot learning curves of training runs: best-so-far speed against evaluations.

    python -m baselines.plot logs/revde_cpg/Spider_1 logs/revde_ann/Spider_1 \\
        logs/ppo_drl/Spider_1 --out docs/learning_curve.png

Reads each run folder's ``evaluations.csv`` (written by ``baselines.train``) and draws,
per run, the speed of every evaluation (dots) and the best so far (line), cm/s, labelled
and coloured as its framework is in the study's figures (:mod:`baselines.frameworks`;
runs of one framework in matplotlib's colours instead, to tell them apart).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from baselines.frameworks import Framework, find
from modbot_gym.cli import ArgumentError, Parser, command, image_path
from modbot_gym.files import read_file, read_json, save_figure

#: The largest evaluations.csv read, bytes: a row is about 40, a run of a million
#: evaluations 40 MB.
MAX_EVALUATIONS_BYTES = 64 << 20


def read_run(run: Path) -> tuple[Framework, str, np.ndarray]:
    """The run's framework, label (framework, robot, seed, folder) and speeds, cm/s.

    The folder name tells apart runs of the same framework and robot; an interrupted
    run says so.

    Raises:
        ValueError: ``evaluations.csv`` or ``config.json`` is missing or not what
            ``baselines.train`` writes; the message names the file.
    """
    path = run / "evaluations.csv"
    try:
        text = read_file(path, MAX_EVALUATIONS_BYTES).decode()
        speeds = np.array([float(row["speed_cm_s"]) for row in csv.DictReader(text.splitlines())])
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ValueError(f"{path} cannot be read ({exc})") from None
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{path} is not an evaluations table of baselines.train ({exc})") from None
    if speeds.size == 0:
        raise ValueError(f"{path} holds no evaluation yet")
    path = run / "config.json"
    try:
        written = read_json(path)
    except (OSError, ValueError) as exc:  # each names the file
        raise ValueError(f"cannot read a run's config: {exc}") from None
    try:
        config = written["config"]
        framework = find(config["algo"], config["policy"])
        robot = config["robot"] or "custom body"
        label = f"{framework.label} ({robot}, seed {config['seed']}, {run.name})"
        status = written.get("ran", {}).get("status", "complete")
    except (KeyError, TypeError, AttributeError, ValueError) as exc:
        raise ValueError(f"{path} is not a run's config ({exc!r})") from None
    if status != "complete":
        label += f", {status}"
    return framework, label, speeds


def plot_runs(runs: list[Path], out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    curves = [read_run(run) for run in runs]
    distinct = len({framework for framework, *_ in curves}) == len(curves)
    fig, ax = plt.subplots(figsize=(7, 4))
    for framework, label, speeds in curves:
        x = np.arange(1, len(speeds) + 1)
        colour = framework.colour if distinct else None
        (line,) = ax.plot(x, np.maximum.accumulate(speeds), label=label, lw=2, color=colour)
        ax.scatter(x, speeds, s=3, alpha=0.25, color=line.get_color())
    ax.set_xlabel("evaluations (30 s episodes)")
    ax.set_ylabel("speed (cm/s): each evaluation, and best so far")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    save_figure(fig, out, dpi=120)
    plt.close(fig)
    return out


@command
def main(argv: list[str] | None = None) -> None:
    parser = Parser(prog="python -m baselines.plot", description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders of baselines.train")
    parser.add_argument("--out", type=Path, default=Path("learning_curve.png"))
    args = parser.parse_args(argv)
    for run in args.runs:
        if not (run / "evaluations.csv").is_file():
            parser.error(f"{run} has no evaluations.csv: not a run folder of baselines.train")
    image_path("--out", args.out)
    try:
        print(f"wrote {plot_runs(args.runs, args.out)}")
    except ValueError as exc:
        raise ArgumentError(str(exc)) from None
    except OSError as exc:
        raise ArgumentError(f"--out {args.out}: {exc.strerror or exc}") from None


if __name__ == "__main__":
    main()
