"""A study's run as its worker executes it: one ``learn()`` on one core, start to end.

A run is one ``learn()`` of the framework as :func:`baselines.train.build_model` builds it
from the :class:`~baselines.train.TrainConfig` of a :class:`RunSpec`; the worker returns
a :class:`RunResult` (every evaluation's fitness, what the run learned, its particulars)
and never touches the database. Torch runs on one thread (:func:`single_threaded`); the
worker pools (:mod:`baselines.study.pools`) hold the BLAS libraries and OpenMP to one.
"""

from __future__ import annotations

import importlib.metadata
import os
import platform
import socket
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from baselines import train

__all__ = [
    "VERSIONED",
    "RunResult",
    "RunSpec",
    "episode_seconds",
    "execute_run",
    "learned_vector",
    "machine_load",
    "single_threaded",
    "versions",
]

#: The packages whose versions each run records.
VERSIONED = ("modbot-gym", "mujoco", "stable-baselines3", "torch", "numpy", "gymnasium")


@dataclass(frozen=True)
class RunSpec:
    """One learning run as a worker receives it."""

    framework: str
    robot: str
    repetition: int
    config: train.TrainConfig

    @property
    def key(self) -> tuple[str, str, int]:
        return self.framework, self.robot, self.repetition


@dataclass(frozen=True)
class RunResult:
    """What a worker returns: every evaluation's fitness (m), what the run learned (its
    controller, its controllers at the checkpoints by evaluation, a black-box search's
    final population: members and fitness) and the run's particulars."""

    fitness: np.ndarray
    timesteps: np.ndarray
    num_params: int
    hyperparameters: dict[str, Any]
    versions: dict[str, str]
    host: str
    started_at: float
    finished_at: float
    controller: np.ndarray | None = None
    checkpoints: dict[int, np.ndarray] = field(default_factory=dict)
    population: tuple[np.ndarray, np.ndarray] | None = None
    load: dict[str, Any] | None = None


@contextmanager
def single_threaded() -> Iterator[None]:
    """torch on one thread, restored afterwards."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(threads)


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in VERSIONED:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def machine_load(start: list[float] | None = None) -> dict[str, Any]:
    """The worker's cores and its load averages (1, 5 and 15 min): ``{"cores": 2,
    "start": [...], "end": [...]}``, ``end`` read now, ``start`` as given (the reading at
    the run's start). A run's seconds say little without the load they were taken under."""
    return {"cores": os.cpu_count(), "start": start, "end": list(os.getloadavg())}


def episode_seconds(model: Any, config: train.TrainConfig) -> float:
    return config.max_episode_steps * model.get_env().get_attr("control_period")[0]


def learned_vector(model: Any) -> np.ndarray:
    """What a run learned, as float64: a black-box run's best controller (its fitness is
    the run's best), a PPO run's final policy."""
    from baselines.black_box import BlackBoxAlgorithm

    if isinstance(model, BlackBoxAlgorithm) and model.best_params is not None:
        return np.array(model.best_params, dtype=np.float64)
    return np.asarray(model.policy.parameters_to_vector(), dtype=np.float64)


def execute_run(spec: RunSpec) -> RunResult:
    """One learning run, start to end, on one core; what a worker executes."""
    from baselines.black_box import BlackBoxAlgorithm
    from baselines.callbacks import FitnessLogger, checkpoint_evaluations

    started = time.time()
    load_at_start = list(os.getloadavg())
    with single_threaded():
        model = train.build_model(spec.config)
        recorder = FitnessLogger(
            None,
            episode_seconds(model, spec.config),
            max_evaluations=spec.config.evaluations,
            checkpoints=checkpoint_evaluations(spec.config.evaluations),
        )
        model.learn(spec.config.total_timesteps, callback=recorder)
        hyperparameters = train.hyperparameters(model)
        controller = learned_vector(model)
        population = model.population() if isinstance(model, BlackBoxAlgorithm) else None
        model.get_env().close()
    return RunResult(
        fitness=np.array(recorder.fitness),
        timesteps=np.array(recorder.timesteps, dtype=np.int64),
        num_params=hyperparameters.pop("num_params"),
        hyperparameters=hyperparameters,
        versions=versions(),
        host=socket.gethostname(),
        started_at=started,
        finished_at=time.time(),
        controller=controller,
        checkpoints=recorder.checkpoints,
        population=population,
        load=machine_load(load_at_start),
    )
