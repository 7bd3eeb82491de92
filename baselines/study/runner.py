"""The study runner: every (framework, robot, repetition) learning run, resumable.

The driver plans the runs into the database, claims each run that is not done under a
lease before it hands it to a worker (one run per worker slot at a time), renews its
leases while the runs go on, and writes each run's evaluations together with its
``done`` status when the worker returns them. Workers never touch the database. Several
drivers may share one database (on one machine or many): a run claimed by one is not
computed by another, and a dead driver's runs are taken over once its leases expire.

Each local run has a worker process of its own: a worker that dies (SIGKILL, out of
memory) fails only its run, which the driver retries up to ``max_attempts`` times in all
(``attempts`` and ``error`` in the runs table say how it went) while the other runs go
on. A run is one ``learn()`` of the framework as
:func:`baselines.train.build_model` builds it from a :class:`~baselines.train.TrainConfig`
made by :meth:`baselines.train.TrainArgs.config`, exactly as ``python -m baselines.train``
makes it.

Seeds: ``run_seed(framework, robot, repetition)`` is the first four bytes of
``sha256(f"{framework}/{robot}/{repetition}")``, big-endian, with the top bit cleared
(0 <= seed < 2**31): the same on every machine and Python process, unlike ``hash()``.

One core per run: black-box evaluation and PPO's 10 environments (its batched
``ModBotVecEnv``, not ``SubprocVecEnv``) run MuJoCo's batch on one thread
(``nthread=1``) in the worker's own process, torch runs on one thread, and the BLAS
libraries are held to one thread through ``OMP_NUM_THREADS`` and friends. Results do not
depend on where a run ran: the same seed gives the same fitness locally and on Ray.
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import json
import multiprocessing
import multiprocessing.connection
import os
import platform
import signal
import socket
import sqlite3
import sys
import threading
import time
import traceback
from collections import deque
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from hashlib import sha256
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

import modbot_gym
from baselines import train
from baselines.frameworks import DEFAULT_FRAMEWORKS, FRAMEWORKS
from baselines.study.database import Database, driver_id
from modbot_gym.cli import (
    FieldError,
    check_physics,
    choose_all,
    integer,
    integrator_option,
    option,
    physics_option,
    timestep_option,
)
from modbot_gym.model import resolve_physics

__all__ = [
    "RunResult",
    "RunSpec",
    "StudySettings",
    "StudySummary",
    "check_study",
    "execute_run",
    "plan_runs",
    "run_seed",
    "run_study",
    "study_settings",
]


#: Environment of every worker: the BLAS libraries and OpenMP on one thread.
SINGLE_THREAD_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
}
#: A driver's lease on a run, s: renewed every LEASE_RENEW_S while the run goes on, so it
#: only runs out when the driver is gone (or frozen) that long.
LEASE_S = 600.0
LEASE_RENEW_S = 20.0
#: How often a driver looks again at runs that another driver holds, s.
POLL_S = 2.0
#: Tries of one run within one ``run_study``: a worker's death or error is retried.
MAX_ATTEMPTS = 3
#: The most repetitions of a study (the paper's 20), and workers at a time: bounds on
#: the plan made up front (10^8 repetitions would be a plan of billions of runs).
MAX_REPETITIONS = 1_000
MAX_WORKERS = 4_096
#: The packages whose versions each run records.
VERSIONED = ("modbot-gym", "mujoco", "stable-baselines3", "torch", "numpy", "gymnasium")


@dataclass(frozen=True)
class StudySettings:
    """What every run of a study shares; a database holds one study's settings only.

    Checked when made; ``study run``'s options of the same names are made from these
    fields.

    Attributes:
        evaluations: episodes per run (the paper's 1000).
        physics: a preset of :data:`modbot_gym.PHYSICS_PRESETS`.
        max_episode_steps: control steps per episode (150 = 30 s; fewer for smoke tests).
        suite: a folder of body specs (``zoo.generate``'s output) whose bodies the robot
            names refer to, or None for the paper's 20; kept as an absolute path. Every
            worker reads it, so on a cluster it must be at the same path on every node.
        env_kwargs: ``key:value`` arguments of every run's environment, as
            ``baselines.train --env-kwargs`` takes them.
        timestep, integrator: overrides of the preset's integration (None: the preset's).

    Raises:
        FieldError: a setting no study can take, named.
    """

    evaluations: int = option(1000, help="30 s episodes per run (default 1000)")
    physics: str = physics_option()
    max_episode_steps: int = option(
        modbot_gym.MAX_EPISODE_STEPS,
        help="control steps per evaluation (default 150 = 30 s; fewer for smoke tests only)",
    )
    suite: str | None = option(
        None, help="a folder of body specs (zoo.generate's output) instead of the paper's 20"
    )
    env_kwargs: tuple[str, ...] = option(
        (),
        metavar="KEY:VALUE",
        help="environment arguments of every run, as train's (recorded in the settings)",
    )
    timestep: float | None = timestep_option()
    integrator: str | None = integrator_option()

    def __post_init__(self) -> None:
        integer("evaluations", self.evaluations, 1, train.MAX_EVALUATIONS + 1)
        integer("max_episode_steps", self.max_episode_steps, 1, train.LONGEST_EPISODE + 1)
        check_physics(self.physics, self.timestep, self.integrator)
        if isinstance(self.env_kwargs, str):
            raise FieldError("{env_kwargs} must be a tuple of key:value strings", "env_kwargs")
        object.__setattr__(self, "env_kwargs", tuple(self.env_kwargs))
        self.environment_arguments()
        if self.suite is not None:
            object.__setattr__(self, "suite", str(Path(self.suite).resolve()))
            self.robots()

    def environment_arguments(self) -> dict[str, Any]:
        """``env_kwargs`` as a dict (:func:`baselines.train.parse_params`)."""
        return train.parse_params(self.env_kwargs, "env_kwargs")

    def robots(self) -> list[str]:
        """The names of the suite's bodies (the paper's 20 without ``suite``)."""
        if self.suite is None:
            return list(modbot_gym.SUITE)
        try:
            return list(modbot_gym.load_suite(self.suite))
        except (FileNotFoundError, ValueError) as exc:  # BodySpecError is a ValueError
            raise FieldError(f"{{suite}}: {exc}", "suite") from None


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


def run_seed(framework: str, robot: str, repetition: int) -> int:
    """The seed of a run: 31 bits of ``sha256(f"{framework}/{robot}/{repetition}")``."""
    digest = sha256(f"{framework}/{robot}/{repetition}".encode()).digest()
    return int.from_bytes(digest[:4], "big") & 0x7FFF_FFFF


def train_config(
    framework: str, robot: str, seed: int, settings: StudySettings
) -> train.TrainConfig:
    """The :class:`~baselines.train.TrainConfig` of a run, as ``baselines.train`` makes it.

    Raises:
        FieldError: a setting that the framework's runs cannot take.
    """
    fw = FRAMEWORKS[framework]
    return train.TrainArgs(
        algo=fw.algo,
        policy=fw.policy,
        robot=robot,
        suite=settings.suite,
        evaluations=settings.evaluations,
        seed=seed,
        physics=settings.physics,
        timestep=settings.timestep,
        integrator=settings.integrator,
        max_episode_steps=settings.max_episode_steps,
        # one MuJoCo thread per run: the black-box evaluator's batch, PPO's batched VecEnv
        params={"nthread": 1},
        env_kwargs=settings.environment_arguments(),
    ).config()


def check_study(
    frameworks: str | Sequence[str],
    robots: str | Sequence[str],
    repetitions: int,
    settings: StudySettings,
    *,
    workers: int | None = None,
    backend: str = "local",
    address: str | None = None,
) -> tuple[list[str], list[str]]:
    """The frameworks and robots of a study by their names (``all``: the suite's every
    robot), after checking the rest of :func:`run_study`'s arguments.

    Raises:
        FieldError: the argument at fault, named.
    """
    frameworks = choose_all(frameworks, list(FRAMEWORKS), "framework", "frameworks")
    robots = choose_all(robots, settings.robots(), "robot", "robots")
    integer("repetitions", repetitions, 1, MAX_REPETITIONS + 1)
    if workers is not None:
        integer("workers", workers, 1, MAX_WORKERS + 1)
    if backend not in ("local", "ray"):
        raise FieldError(f"unknown {{backend}} {backend!r}; choose local or ray", "backend")
    if address and backend != "ray":
        raise FieldError("{address} needs {backend} ray", "address", "backend")
    if backend == "ray" and importlib.util.find_spec("ray") is None:
        raise FieldError(
            "{backend} ray needs Ray: pip install ray (or '.[ray]' in the clone)", "backend"
        )
    return frameworks, robots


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


#: The modules a run needs (torch and SB3 with them), imported once in the fork server.
LEARNERS = ("baselines.callbacks", "baselines.cmaes", "baselines.ppo", "baselines.revde")


def _versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in VERSIONED:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def _episode_seconds(model: Any, config: train.TrainConfig) -> float:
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
    with single_threaded():
        model = train.build_model(spec.config)
        recorder = FitnessLogger(
            None,
            _episode_seconds(model, spec.config),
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
        versions=_versions(),
        host=socket.gethostname(),
        started_at=started,
        finished_at=time.time(),
        controller=controller,
        checkpoints=recorder.checkpoints,
        population=population,
    )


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
    with single_threaded():
        for name in frameworks:
            config = train_config(name, robot, 0, settings)
            if config.preset != settings.physics:  # as-run: the CPG's runs have their own
                own = resolve_physics(
                    config.preset, timestep=settings.timestep, integrator=settings.integrator
                )
                out[f"physics_settings/{name}"] = own.to_dict()
            model = train.build_model(config)
            hyperparameters = train.hyperparameters(model)
            hyperparameters.pop("num_params", None)
            out[f"hyperparameters/{name}"] = hyperparameters
            out["episode_seconds"] = _episode_seconds(model, config)
            model.get_env().close()
    return out


# --------------------------------------------------------------------------- backends
def _end_with(driver: int) -> None:
    """Worker initializer: exit once the driver is gone (after a SIGKILL nobody says so)."""

    def watch() -> None:
        while True:
            time.sleep(2.0)
            try:
                os.kill(driver, 0)
            except ProcessLookupError:
                os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


class WorkerDied(RuntimeError):
    """A run's worker process ended without a result (killed, out of memory)."""


def _work(spec: RunSpec, conn: multiprocessing.connection.Connection, driver: int) -> None:
    """A local worker process: one run, its result or its traceback sent to the driver."""
    _end_with(driver)
    try:
        conn.send((True, execute_run(spec)))
    except BaseException:
        conn.send((False, traceback.format_exc()))
    finally:
        conn.close()


@dataclass(eq=False)  # hashable by identity: a key of the driver's runs in flight
class _Worker:
    process: multiprocessing.process.BaseProcess
    conn: multiprocessing.connection.Connection


class _LocalPool:
    """One worker process per run on this machine (forkserver, or spawn where there is none).

    A process per run, not a pool of reused ones: a pool's worker that dies breaks the
    whole pool and every run in it, a process of its own fails only its run.
    """

    def __init__(self, workers: int):
        os.environ.update(SINGLE_THREAD_ENV)  # inherited by the workers as they start
        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
        if context.get_start_method() == "forkserver":
            # Imported once in the fork server, so each worker starts without importing torch.
            context.set_forkserver_preload([__name__, *LEARNERS])
        self.context = context
        self.slots = workers
        self.workers: list[_Worker] = []

    def submit(self, spec: RunSpec) -> _Worker:
        receive, send = self.context.Pipe(duplex=False)
        process = self.context.Process(
            target=_work, args=(spec, send, os.getpid()), name="/".join(map(str, spec.key))
        )
        worker = _Worker(process, receive)
        # Listed before it starts: a Ctrl-C or SIGTERM within start() still has close()
        # kill it, where the driver would otherwise wait for it at exit.
        self.workers.append(worker)
        process.start()
        send.close()  # the worker's end: EOF here once the worker is gone
        return worker

    def wait(self, handles: Iterable[_Worker], timeout: float) -> list[_Worker]:
        # The pipe, not only the process: a large result must be read before it can exit.
        by_object: dict[Any, _Worker] = {}
        for worker in handles:
            by_object[worker.conn] = worker
            by_object[worker.process.sentinel] = worker
        ready = multiprocessing.connection.wait(list(by_object), timeout)
        return list(dict.fromkeys(by_object[obj] for obj in ready))

    def result(self, worker: _Worker) -> RunResult:
        try:
            ok, payload = worker.conn.recv()
        except (EOFError, OSError):
            ok, payload = None, None
        finally:
            worker.conn.close()
            worker.process.join()
            self.workers.remove(worker)
        if ok is None:
            code = worker.process.exitcode
            how = (
                f"killed by signal {signal.Signals(-code).name}"
                if code is not None and code < 0
                else f"exit status {code}"
            )
            raise WorkerDied(f"the worker process died without a result ({how})")
        if not ok:
            raise RuntimeError(payload)
        return payload

    def close(self) -> None:
        for worker in self.workers:
            if worker.process.pid is not None:  # started
                worker.process.kill()
                worker.process.join()
            worker.conn.close()
        self.workers.clear()


class _RayPool:
    """Ray tasks of one CPU each, on the Ray this process runs or on one it starts.

    Where ``ray.is_initialized()`` (the caller runs Ray) the tasks go to that Ray, and
    ``address`` is not used; else Ray is started at ``address`` (None: a local Ray of
    ``workers`` CPUs). :meth:`close` shuts down only a Ray started here. The tasks run
    :func:`execute_run`, whose module imports :mod:`modbot_gym`, so a worker has the
    ModBot ids registered (a task of the caller's own that calls ``gym.make`` on a bare
    ModBot id needs ``import modbot_gym`` in it, or the ``modbot_gym:`` prefix).
    """

    def __init__(self, workers: int | None, address: str | None):
        import ray

        self.ray = ray
        #: Whether this pool started Ray, and so shuts it down.
        self.started = not ray.is_initialized()
        if self.started:
            ray.init(
                address=address,
                num_cpus=workers if address is None else None,
                include_dashboard=False,
                logging_level="WARNING",
            )
        self.slots = workers or int(ray.cluster_resources().get("CPU", 1))
        # No retries of Ray's own: the driver retries a failed run, and records it.
        self.task = ray.remote(
            num_cpus=1, max_retries=0, runtime_env={"env_vars": SINGLE_THREAD_ENV}
        )(execute_run)

    def submit(self, spec: RunSpec) -> Any:
        return self.task.remote(spec)

    def wait(self, handles: Iterable[Any], timeout: float) -> list[Any]:
        ready, _ = self.ray.wait(list(handles), num_returns=1, timeout=timeout)
        return ready

    def result(self, handle: Any) -> RunResult:
        return self.ray.get(handle)

    def close(self) -> None:
        if self.started:
            self.ray.shutdown()


@dataclass(frozen=True)
class StudySummary:
    """What one ``run_study`` did: runs of the plan, done before it started, done by it,
    done meanwhile by another driver sharing the database, and failed (every try)."""

    planned: int
    done_before: int
    done_now: int
    failed: int
    done_elsewhere: int = 0


def default_workers() -> int:
    """The cores this process may use."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def run_study(
    db_path: str | Path,
    frameworks: str | Sequence[str] = DEFAULT_FRAMEWORKS,
    robots: str | Sequence[str] = "all",
    repetitions: int = 20,
    settings: StudySettings = StudySettings(),
    *,
    workers: int | None = None,
    backend: str = "local",
    address: str | None = None,
    progress: bool = True,
    max_attempts: int = MAX_ATTEMPTS,
    lease_s: float = LEASE_S,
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
        bodies = {f"body/{s.robot}": str(s.config.body) for s in specs}
        db.check_settings({**study_settings(frameworks, robots[0], settings), **bodies})
        db.plan(
            (s.framework, s.robot, s.repetition, s.config.seed, json.dumps(s.config.to_dict()))
            for s in specs
        )
        db.restart_failed(s.key for s in specs)
        statuses = db.statuses(s.key for s in specs)
        queue = deque(s for s in specs if statuses[s.key] != "done")
        summary = {"done_before": len(specs) - len(queue), "done_now": 0, "failed": 0}
        summary["done_elsewhere"] = 0
        if queue:
            if backend == "ray":
                pool: _LocalPool | _RayPool = _RayPool(workers, address)
            else:
                pool = _LocalPool(workers or default_workers())
            bar = tqdm(
                total=len(specs),
                initial=summary["done_before"],
                unit="run",
                disable=not progress,
                file=sys.stderr,
            )
            try:
                _drive(db, pool, owner, queue, summary, bar, max_attempts, lease_s)
            finally:
                bar.close()
                pool.close()
                db.release(owner)
    return StudySummary(planned=len(specs), **summary)


def _drive(
    db: Database,
    pool: _LocalPool | _RayPool,
    owner: str,
    queue: deque[RunSpec],
    summary: dict[str, int],
    bar: tqdm,
    max_attempts: int,
    lease_s: float,
) -> None:
    """Claim, run and record the runs of ``queue`` until none is left."""
    in_flight: dict[Any, RunSpec] = {}
    held: list[RunSpec] = []  # runs another live driver holds: looked at again later
    tries: dict[tuple[str, str, int], int] = {}
    renewed = time.monotonic()
    while queue or in_flight or held:
        while queue and len(in_flight) < pool.slots:
            spec = queue.popleft()
            state = db.claim(spec.key, owner, lease_s)
            if state == "claimed":
                tries[spec.key] = tries.get(spec.key, 0) + 1
                in_flight[pool.submit(spec)] = spec
            elif state == "held":
                held.append(spec)
            else:  # another driver finished it meanwhile
                summary["done_elsewhere" if state == "done" else "failed"] += 1
                bar.update()
        if not in_flight:
            if held:
                time.sleep(POLL_S)
                queue.extend(held)
                held.clear()
            continue
        ready = pool.wait(in_flight, timeout=LEASE_RENEW_S)
        if time.monotonic() - renewed >= LEASE_RENEW_S / 2:
            db.renew(owner, lease_s)
            renewed = time.monotonic()
        for handle in ready:
            spec = in_flight.pop(handle)
            _finish(db, pool, owner, handle, spec, tries, queue, held, summary, bar, max_attempts)


def _finish(
    db: Database,
    pool: _LocalPool | _RayPool,
    owner: str,
    handle: Any,
    spec: RunSpec,
    tries: dict[tuple[str, str, int], int],
    queue: deque[RunSpec],
    held: list[RunSpec],
    summary: dict[str, int],
    bar: tqdm,
    max_attempts: int,
) -> None:
    """Store a returned run, or record its failure and queue it again while tries remain."""
    name = "/".join(map(str, spec.key))
    error = None
    try:
        result = pool.result(handle)
    except RuntimeError as exc:  # the run raised in its worker (its traceback), or it died
        result, error = None, str(exc.args[0]) if exc.args else type(exc).__name__
    except Exception:  # Ray's errors for a task that failed or whose worker died
        result, error = None, traceback.format_exc()
    if result is not None:
        try:
            if not db.record_done(spec.key, owner, **vars(result)):
                bar.write(
                    f"{name}: its lease ran out, another driver has it: not stored", sys.stderr
                )
                held.append(spec)
                return
            summary["done_now"] += 1
        except sqlite3.IntegrityError as exc:  # e.g. a NaN fitness
            error = f"{type(exc).__name__}: cannot store: {exc}"
    if error is not None:
        retry = tries[spec.key] < max_attempts
        db.record_failed(spec.key, owner, error, retry=retry)
        last = error.strip().splitlines()[-1] if error.strip() else "unknown error"
        note = "; retrying" if retry else ""
        bar.write(
            f"{name} failed (try {tries[spec.key]} of {max_attempts}): {last}{note}", sys.stderr
        )
        if retry:
            queue.append(spec)
            return
        summary["failed"] += 1
    bar.update()
    bar.set_postfix(failed=summary["failed"], refresh=False)
