"""A run's folder and its files: where a run goes, and each file written whole.

``<log-dir>/<algo>_<policy>/<Name>_<N>/``, made new by ``mkdir`` (:func:`new_run_dir`);
every file but SB3's logger's is written whole or not at all, never through a link
(:func:`modbot_gym.files.write_file`). The table of its files is
:mod:`baselines.train`'s.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from baselines.train.config import TrainConfig
from modbot_gym.cli import FieldError
from modbot_gym.files import make_folder, write_file

#: The run folder's configuration: ``config`` (:meth:`TrainConfig.to_dict`), the
#: ``hyperparameters``, the command line (``argv``) and what ran (``ran``).
CONFIG_FILE = "config.json"
#: The run folder's folder of controllers at the checkpoints, one ``evaluation_<n>.npy``
#: each (:func:`checkpoint_path`).
CHECKPOINT_DIR = "checkpoints"
#: The run folder's file of the black-box search's final population.
POPULATION_FILE = "population.npz"


def run_name(config: TrainConfig) -> str:
    """``--name``, else the robot's name (``Spider``), else ``Body-<8 hex of the spec>``."""
    if config.name is not None:
        return config.name
    if config.robot is not None:
        return config.robot.capitalize()
    return "Body-" + hashlib.sha1(str(config.body).encode()).hexdigest()[:8]


def new_run_dir(log_dir: str | Path, config: TrainConfig) -> Path:
    """``<log_dir>/<algo>_<policy>/<Robot>_<N>``, N one more than any run there already.

    Raises:
        FieldError: of ``log_dir``, where no folder can be made in it.
    """
    try:
        parent = make_folder(Path(log_dir) / f"{config.algo}_{config.policy}")
    except OSError as exc:
        raise FieldError(f"{{log_dir}} {log_dir}: {exc.strerror or exc}", "log_dir") from None
    prefix = run_name(config) + "_"
    taken = [
        int(p.name[len(prefix) :])
        for p in parent.glob(prefix + "*")
        if p.name[len(prefix) :].isdigit()
    ]
    number = max(taken, default=0) + 1
    while True:  # mkdir without exist_ok claims the number even against a parallel run
        run = parent / f"{prefix}{number}"
        try:
            run.mkdir()
            return run
        except FileExistsError:
            number += 1
        except OSError as exc:
            raise FieldError(f"{{log_dir}} {log_dir}: {exc.strerror or exc}", "log_dir") from None


def checkpoint_path(run: Path, evaluation: int) -> Path:
    """The controller of a run folder at checkpoint ``evaluation``."""
    return run / CHECKPOINT_DIR / f"evaluation_{evaluation}.npy"


def write_checkpoint(run: Path, evaluation: int, vector: np.ndarray) -> None:
    """``checkpoints/evaluation_<n>.npy``, atomically."""
    write_file(checkpoint_path(run, evaluation), lambda file: np.save(file, vector))


def write_best_params(run: Path, vector: np.ndarray) -> None:
    """``best_params.npy``, atomically."""
    write_file(run / "best_params.npy", lambda file: np.save(file, vector))


def write_population(run: Path, model: Any) -> None:
    """``population.npz`` of a black-box search (:meth:`BlackBoxAlgorithm.population
    <baselines.black_box.BlackBoxAlgorithm.population>`), atomically; nothing for PPO or
    before the first generation."""
    from baselines.black_box import BlackBoxAlgorithm

    found = model.population() if isinstance(model, BlackBoxAlgorithm) else None
    if found is not None:
        params, fitness = found
        write_file(
            run / POPULATION_FILE, lambda file: np.savez(file, params=params, fitness=fitness)
        )


def write_config(run: Path, config: TrainConfig, hparams: dict[str, Any], ran: dict) -> None:
    """``config.json``: the command line, the config, the hyperparameters and what ran."""
    written = {"config": config.to_dict(), "hyperparameters": hparams, "argv": sys.argv, "ran": ran}
    write_file(run / CONFIG_FILE, json.dumps(written, indent=2))
