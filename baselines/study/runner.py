"""The study runner: every (framework, robot, repetition) learning run, resumable.

The driver (:func:`run_study`) plans the runs into the database, claims each run that is
not done under a lease before it hands it to a worker (one run per worker slot at a
time), renews its leases while the runs go on, and writes each run's evaluations together
with its ``done`` status when the worker returns them. Workers never touch the database.
Several drivers may share one database (on one machine or many): a run claimed by one is
not computed by another, and a dead driver's runs are taken over once its leases expire.

Each local run has a worker process of its own: a worker that dies (SIGKILL, out of
memory) fails only its run, which the driver retries up to ``max_attempts`` times in all
(``attempts`` and ``error`` in the runs table say how it went) while the other runs go
on. A run is one ``learn()`` of the framework as
:func:`baselines.train.build_model` builds it from a :class:`~baselines.train.TrainConfig`
made by :func:`baselines.train.make_config`, exactly as ``python -m baselines.train``
makes it.

Seeds: ``run_seed(framework, robot, repetition)`` is the first four bytes of
``sha256(f"{framework}/{robot}/{repetition}")``, big-endian, with the top bit cleared
(0 <= seed < 2**31): the same on every machine and Python process, unlike ``hash()``.

One core per run: black-box evaluation and PPO's 10 environments (its batched
``ModBotVecEnv``, not ``SubprocVecEnv``) run MuJoCo's batch on one thread
(``nthread=1``) in the worker's own process, torch runs on one thread, and the BLAS
libraries are held to one thread through ``OMP_NUM_THREADS`` and friends. Results do not
depend on where a run ran: the same seed gives the same fitness locally and on Ray.

The parts are modules of their own: :mod:`baselines.study.settings` (the settings and the
other arguments, checked), :mod:`baselines.study.worker` (a run as its worker executes
it), :mod:`baselines.study.pools` (worker processes, Ray tasks) and
:mod:`baselines.study.driver` (the lease loop over the runs); this module makes the runs'
configs and the settings' stored form, and runs a study. Their names are importable from
here too.
"""

from __future__ import annotations

import json
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from hashlib import sha256
from pathlib import Path
from typing import Any

from baselines import train
from baselines.frameworks import DEFAULT_FRAMEWORKS, FRAMEWORKS
from baselines.study.database import Database, SettingsMismatch, driver_id
from baselines.study.driver import LEASE_RENEW_S, LEASE_S, MAX_ATTEMPTS, POLL_S, drive
from baselines.study.pools import (
    LEARNERS,
    SINGLE_THREAD_ENV,
    LocalPool,
    RayPool,
    WorkerDied,
    default_workers,
)
from baselines.study.settings import MAX_REPETITIONS, MAX_WORKERS, StudySettings, check_study
from baselines.study.worker import (
    VERSIONED,
    RunResult,
    RunSpec,
    episode_seconds,
    execute_run,
    learned_vector,
    single_threaded,
)
from modbot_gym.model import resolve_physics

__all__ = [
    "DEFAULT_FRAMEWORKS",
    "FRAMEWORKS",
    "LEARNERS",
    "LEASE_RENEW_S",
    "LEASE_S",
    "MAX_ATTEMPTS",
    "MAX_REPETITIONS",
    "MAX_WORKERS",
    "POLL_S",
    "SINGLE_THREAD_ENV",
    "VERSIONED",
    "RunResult",
    "RunSpec",
    "StudySettings",
    "StudySummary",
    "WorkerDied",
    "check_study",
    "default_workers",
    "execute_run",
    "learned_vector",
    "plan_runs",
    "run_seed",
    "run_study",
    "single_threaded",
    "study_settings",
    "train_config",
]


def run_seed(framework: str, robot: str, repetition: int) -> int:
    """The seed of a run: 31 bits of ``sha256(f"{framework}/{robot}/{repetition}")``."""
    digest = sha256(f"{framework}/{robot}/{repetition}".encode()).digest()
    return int.from_bytes(digest[:4], "big") & 0x7FFF_FFFF


def train_config(
    framework: str, robot: str, seed: int, settings: StudySettings
) -> train.TrainConfig:
    """The :class:`~baselines.train.TrainConfig` of a run, as ``baselines.train`` makes it
    (:func:`baselines.train.make_config`).

    Raises:
        FieldError: a setting that the framework's runs cannot take.
    """
    fw = FRAMEWORKS[framework]
    integrator, timestep = settings.integration(framework)
    return train.make_config(
        algo=fw.algo,
        policy=fw.policy,
        robot=robot,
        suite=settings.suite,
        evaluations=settings.evaluations,
        seed=seed,
        physics=settings.physics,
        timestep=timestep,
        integrator=integrator,
        max_episode_steps=settings.max_episode_steps,
        # one MuJoCo thread per run: the black-box evaluator's batch, PPO's batched VecEnv
        params={**settings.params.get(framework, {}), "nthread": 1},
        env_kwargs=settings.environment_arguments(),
    )


def plan_runs(
    frameworks: Sequence[str], robots: Sequence[str], repetitions: int, settings: StudySettings
) -> list[RunSpec]:
    """Every run of a study, repetition by repetition so that early results cover all."""
    return [
        RunSpec(f, r, k, train_config(f, r, run_seed(f, r, k), settings))
        for k in range(repetitions)
        for r in robots
        for f in frameworks
    ]


def study_settings(frameworks: Sequence[str], robot: str, settings: StudySettings) -> dict:
    """The meta entries of a study: its settings and each framework's hyperparameters.

    The hyperparameters are those of a model built on ``robot``, less ``num_params``
    (the only one that depends on the robot). The suite folder's path is not a setting:
    the bodies' specs are (``body/<robot>``, added by :func:`run_study`), so a folder
    may move but its files may not change.
    """
    out: dict[str, Any] = {"evaluations": settings.evaluations, "physics": settings.physics}
    # the model and integration, so that a preset redefined later is noticed
    physics = resolve_physics(
        settings.physics, timestep=settings.timestep, integrator=settings.integrator
    )
    out["physics_settings"] = physics.to_dict()
    out["max_episode_steps"] = settings.max_episode_steps
    # each absent unless given: databases made before these flags still match
    if settings.env_kwargs:
        out["env_kwargs"] = settings.environment_arguments()
    for name in ("timestep", "integrator"):
        if getattr(settings, name) is not None:
            out[name] = getattr(settings, name)
    if settings.integrations:
        out["integrations"] = dict(settings.integrations)
    if settings.params:
        out["params"] = dict(settings.params)
    with single_threaded():
        for name in frameworks:
            config = train_config(name, robot, 0, settings)
            # as-run: the CPG's runs have a model of their own; --integration, its step
            if config.preset != settings.physics or name in settings.integrations:
                integrator, timestep = settings.integration(name)
                own = resolve_physics(config.preset, timestep=timestep, integrator=integrator)
                out[f"physics_settings/{name}"] = own.to_dict()
            model = train.build_model(config)
            hyperparameters = train.hyperparameters(model)
            hyperparameters.pop("num_params", None)
            out[f"hyperparameters/{name}"] = hyperparameters
            out["episode_seconds"] = episode_seconds(model, config)
            model.get_env().close()
    return out


@dataclass(frozen=True)
class StudySummary:
    """What one ``run_study`` did: runs of the plan, done before it started, done by it,
    done meanwhile by another driver sharing the database, and failed (every try)."""

    planned: int
    done_before: int
    done_now: int
    failed: int
    done_elsewhere: int = 0


def run_study(
    db_path: str | Path,
    frameworks: str | Sequence[str] = DEFAULT_FRAMEWORKS,
    robots: str | Sequence[str] = "all",
    repetitions: int = 20,
    settings: StudySettings = StudySettings(),  # noqa: B008 (frozen: never changed)
    *,
    workers: int | None = None,
    backend: str = "local",
    address: str | None = None,
    progress: bool = True,
    max_attempts: int = MAX_ATTEMPTS,
    lease_s: float = LEASE_S,
    projection: dict[str, Any] | None = None,
) -> StudySummary:
    """Run every run of the study that the database at ``db_path`` does not hold yet.

    Args:
        db_path: the SQLite file (created if missing).
        frameworks: names of :data:`baselines.frameworks.FRAMEWORKS` (a list, or ``"a,b"``).
        robots: names of the suite's robots (:data:`modbot_gym.SUITE`, or those of
            ``settings.suite``), or ``"all"``.
        repetitions: runs per framework and robot.
        settings: the study's settings.
        workers: runs at a time; default every core (local) or every CPU of the Ray cluster.
        backend: ``"local"`` (worker processes) or ``"ray"``.
        address: the Ray cluster (``"auto"``, ``"ray://host:10001"``); None starts a local
            Ray. Where this process already runs Ray (``ray.init`` before), the runs go
            to that Ray, ``address`` is not used, and it is left running at the end.
        progress: a tqdm bar over the runs on stderr.
        max_attempts: tries of a run whose worker fails or dies, in this call.
        lease_s: how long this driver's claim on a run lasts unless renewed, s (renewed
            every :data:`LEASE_RENEW_S`); another driver takes the run over after that.
        projection: what ``study run`` projected the study to cost
            (:func:`baselines.study.status.projection_record`), kept in the database's
            ``projection`` entry if it holds none yet (its first start's), for the
            report's cost to be set against.

    Runs that another live driver holds are waited for (they end done, or their lease
    expires and this driver takes them over), so when this returns with nothing failed
    every run of the plan is done. A script that calls this with the local backend needs
    the ``if __name__ == "__main__":`` guard: the workers start by forkserver (or spawn)
    and import it.

    Raises:
        FieldError: an argument no study can take (a ``ValueError``), named, before the
            database is opened.
        DatabaseError: the file is not a usable study database (left untouched).
        SettingsMismatch: the database holds a study with other settings.
    """
    frameworks, robots = check_study(
        frameworks, robots, repetitions, settings, workers=workers, backend=backend, address=address
    )
    specs = plan_runs(frameworks, robots, repetitions, settings)
    owner = driver_id()
    with Database(db_path) as db:
        queue = _open_plan(db, specs, frameworks, robots[0], settings)
        if projection is not None:
            db.keep_projection(projection)
        summary = {"done_before": len(specs) - len(queue), "done_now": 0, "failed": 0}
        summary["done_elsewhere"] = 0
        if queue:
            pool = RayPool(workers, address) if backend == "ray" else LocalPool(workers)
            limits = {"max_attempts": max_attempts, "lease_s": lease_s}
            drive(db, pool, owner, queue, summary, planned=len(specs), progress=progress, **limits)
    return StudySummary(planned=len(specs), **summary)


def _check_per_framework(db: Database, settings: StudySettings) -> None:
    """Refuse ``settings.integrations`` or ``settings.params`` other than those of the
    study the database holds.

    The settings' check compares only the keys both hold, and these two (as the
    ``physics_settings/<framework>`` the first adds) are recorded only when given:
    without this, a study resumed with ``--integration`` or ``--params`` dropped or added
    would plan its new runs otherwise than its first ones.

    Raises:
        SettingsMismatch: the database holds a study with other per-framework settings.
    """
    stored = db.settings()  # a new database holds its schema_version alone
    if "evaluations" not in stored:
        return
    for name in ("integrations", "params"):
        wanted = json.loads(json.dumps(getattr(settings, name)))
        if stored.get(name, {}) != wanted:
            raise SettingsMismatch(
                f"{db.path} holds a study with other settings ({name} "
                f"{json.dumps(stored.get(name, {}))} there, {json.dumps(wanted)} now); use "
                "another --db or the same settings"
            )


def _open_plan(
    db: Database,
    specs: list[RunSpec],
    frameworks: Sequence[str],
    robot: str,
    settings: StudySettings,
) -> deque[RunSpec]:
    """Check the study's settings (and the bodies' specs) against the database's, plan its
    runs there, make its failed runs pending again, and return those not done yet.

    Raises:
        SettingsMismatch: the database holds a study with other settings.
    """
    bodies = {f"body/{s.robot}": str(s.config.body) for s in specs}
    _check_per_framework(db, settings)
    db.check_settings({**study_settings(frameworks, robot, settings), **bodies})
    db.plan(
        (s.framework, s.robot, s.repetition, s.config.seed, json.dumps(s.config.to_dict()))
        for s in specs
    )
    db.restart_failed(s.key for s in specs)
    statuses = db.statuses(s.key for s in specs)
    return deque(s for s in specs if statuses[s.key] != "done")
