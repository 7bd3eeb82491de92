"""The training of one run: its model, its run folder, the learning, what it found.

:func:`train` is the library's: it raises :class:`~modbot_gym.cli.FieldError` for a
configuration no run can take (a ``ValueError`` naming the field) and
:class:`~modbot_gym.cli.Interrupted` when Ctrl-C or SIGTERM ends it early. :func:`main`
is the command line's: it turns a ``FieldError`` into one line and exit status 2.
"""

from __future__ import annotations

import signal
import sys
import time
from pathlib import Path
from typing import Any

from baselines.train.args import TrainArgs, build_parser
from baselines.train.config import TrainConfig
from baselines.train.model import (
    checked_model,
    deterministic_speed,
    duration,
    estimate_seconds,
    hyperparameters,
    record_best,
)
from baselines.train.run_folder import (
    CHECKPOINT_DIR,
    new_run_dir,
    run_name,
    write_best_params,
    write_checkpoint,
    write_config,
    write_population,
)
from modbot_gym.cli import (
    FieldError,
    Interrupted,
    command,
    from_args,
    signal_of,
    sigterm_as_ctrl_c,
)
from modbot_gym.files import write_file


def train(
    config: TrainConfig, log_dir: str | Path = "logs", *, video: bool = False, verbose: int = 0
) -> Path:
    """Run one training as configured; returns the run folder.

    Ctrl-C, or SIGTERM while it learns (:func:`sigterm_as_ctrl_c`), ends the run
    cleanly: the best parameters so far and the model are saved, ``config.json`` says
    ``"complete": false, "status": "interrupted"``, and :class:`Interrupted` (exit
    status 130 for Ctrl-C, 143 for SIGTERM, from the command line) is raised after one
    line.

    Args:
        config: the run.
        log_dir: where its run folder is made (:func:`~baselines.train.new_run_dir`).
        video: also record the best gait (``best_gait.gif``, and on TensorBoard).
        verbose: 1 prints SB3's table each generation or update.

    Returns:
        The run folder.

    Raises:
        FieldError: a hyperparameter the algorithm itself refuses (of ``params``), or a
            ``log_dir`` no folder can be made in.
        Interrupted: Ctrl-C or SIGTERM ended the run; what it found is saved.
    """
    model = checked_model(config)
    estimate, step = estimate_seconds(config, model)
    print(
        f"estimated wall time: {duration(estimate)} for {config.total_timesteps} control "
        f"steps (one took {1000 * step:.1f} ms here; simulation only)",
        flush=True,
    )
    run = new_run_dir(log_dir, config)
    hparams, fitness_log = _start(run, config, model, verbose)
    start = time.perf_counter()
    interrupted = _learn(model, config, fitness_log)
    ran = _save(run, config, model, hparams, fitness_log, interrupted, start)
    best = fitness_log.best_parameters
    speed = deterministic_speed(model, config, best)
    ran["deterministic_speed_cm_s"] = speed
    model.logger.record("eval/deterministic_speed_cm_s", speed)
    model.logger.record("eval/best_sampled_speed_cm_s", ran["best_speed_cm_s"])
    model.logger.dump(step=model.num_timesteps)
    if video:
        record_best(model, config, run, best)
    write_config(run, config, hparams, ran)
    _print_result(run, config, model, fitness_log, speed, time.perf_counter() - start)
    return run


def _start(run: Path, config: TrainConfig, model: Any, verbose: int) -> tuple[dict, Any]:
    """The run folder's logger, ``config.json`` (``"running"``), the checkpoints' folder
    and TensorBoard's HParams; returns the hyperparameters and the fitness logger."""
    from stable_baselines3.common.logger import HParam, configure

    from baselines.callbacks import FitnessLogger, checkpoint_evaluations

    model.set_logger(configure(str(run), ["csv", "tensorboard"] + (["stdout"] if verbose else [])))
    hparams = hyperparameters(model)
    # "running" until the end: a killed run's folder says so
    write_config(run, config, hparams, {"complete": False, "status": "running"})
    episode_seconds = config.max_episode_steps * model.get_env().get_attr("control_period")[0]
    (run / CHECKPOINT_DIR).mkdir()
    fitness_log = FitnessLogger(
        run / "evaluations.csv",
        episode_seconds,
        max_evaluations=config.evaluations,
        checkpoints=checkpoint_evaluations(config.evaluations),
        on_checkpoint=lambda evaluation, vector: write_checkpoint(run, evaluation, vector),
    )
    model.logger.record(
        "hparams",
        HParam(
            {**hparams, "algo": config.algo, "policy": config.policy, "seed": config.seed},
            {"fitness/best_so_far": 0.0},
        ),
        exclude=("stdout", "log", "json", "csv"),
    )
    return hparams, fitness_log


def _learn(model: Any, config: TrainConfig, fitness_log: Any) -> signal.Signals | None:
    """Learn the budget; returns the signal that ended it early (Ctrl-C, SIGTERM), if any."""
    from stable_baselines3.common.callbacks import CallbackList, ProgressBarCallback

    from baselines.callbacks import ProgressLines

    # a bar on a terminal; in a log file (or a pipe) a plain line every 10 s
    progress = ProgressBarCallback() if sys.stdout.isatty() else ProgressLines(fitness_log)
    callbacks = CallbackList([fitness_log, progress])
    try:
        with sigterm_as_ctrl_c():
            model.learn(config.total_timesteps, callback=callbacks)
    except KeyboardInterrupt as exc:
        callbacks.on_training_end()  # closes evaluations.csv and the progress bar
        return signal_of(exc)
    return None


def _save(
    run: Path,
    config: TrainConfig,
    model: Any,
    hparams: dict[str, Any],
    fitness_log: Any,
    interrupted: signal.Signals | None,
    start: float,
) -> dict[str, Any]:
    """``model.zip``, the population and the best parameters; returns what ran (its
    ``seconds`` since ``start``, a ``time.perf_counter()``).

    Raises:
        Interrupted: the run was ended early (``config.json`` says so, what it found is
            saved).
    """
    write_file(run / "model.zip", model.save)  # SB3's save and ours take a binary file
    write_population(run, model)
    best, best_fitness = fitness_log.best_parameters, fitness_log.best_so_far
    ran: dict[str, Any] = {
        "complete": interrupted is None,
        "status": "complete" if interrupted is None else "interrupted",
        "evaluations": fitness_log.count,
        "timesteps": int(model.num_timesteps),
        "seconds": round(time.perf_counter() - start, 1),
    }
    if best is None:  # interrupted before the first evaluation finished
        write_config(run, config, hparams, ran)
        raise Interrupted(
            f"interrupted before any evaluation finished; {run} holds model.zip",
            interrupted,
            "train",
        )
    write_best_params(run, best)
    sampled = fitness_log.speed(best_fitness)
    ran["best_speed_cm_s"] = sampled
    if interrupted is not None:
        write_config(run, config, hparams, ran)
        raise Interrupted(
            f"interrupted after {fitness_log.count} of {config.evaluations} evaluations: "
            f"best so far {sampled:.3f} cm/s saved in {run} (config.json marks it incomplete)",
            interrupted,
            "train",
        )
    return ran


def _print_result(
    run: Path, config: TrainConfig, model: Any, fitness_log: Any, speed: float, elapsed: float
) -> None:
    """The run's last line: what it found, what enjoy replays, and the files written."""
    from baselines.black_box import BlackBoxAlgorithm

    sampled = fitness_log.speed(fitness_log.best_so_far)
    if isinstance(model, BlackBoxAlgorithm):  # deterministic: the best is what enjoy replays
        result = (
            f"best speed {speed:.3f} cm/s ({fitness_log.best_so_far:.4f} m; what enjoy replays)"
        )
    else:
        result = (
            f"deterministic policy (what enjoy replays) {speed:.3f} cm/s, "
            f"best sampled episode {sampled:.3f} cm/s"
        )
    files = ", ".join(sorted(p.name + "/" * p.is_dir() for p in run.iterdir()))
    print(
        f"{config.algo}+{config.policy} on {run_name(config)}: {result} after "
        f"{fitness_log.count} evaluations, {elapsed:.0f} s; wrote {run}/: {files}"
    )


@command
def main(argv: list[str] | None = None) -> Path:
    """``python -m baselines.train``: a mistaken option is one line and exit status 2.

    Returns:
        The run folder.
    """
    parser = build_parser()
    args = from_args(TrainArgs, parser.parse_args(argv), parser)
    try:
        config = args.config()
    except FieldError as error:
        raise parser.fail(error) from None
    # The networks are small: one torch thread runs PPO's update many times faster than
    # one per core, whose threads also fight MuJoCo's batch for the cores
    # (python -m benchmarks.ppo_speed --torch-threads 0 against the default 1).
    import torch

    torch.set_num_threads(1)
    try:
        return train(config, args.log_dir, video=args.video, verbose=args.verbose)
    except FieldError as error:  # the algorithm's own refusal of a hyperparameter
        raise parser.fail(error) from None
