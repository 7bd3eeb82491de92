"""What the study's runs learned, replayed: under the study's integration and under others.

    python -m baselines.study replay --db study.sqlite                  # + rk4:0.0005
    python -m baselines.study replay --db study.sqlite --against rk4:0.00025 --draws 8
    python -m baselines.study replay --db study.sqlite --relearn         # older runs too

A study's fitness is what each run found while it learned, under the study's integration.
An optimiser may find gaits that lean on that integration's error, and a chaotic gait's
best episode may be a lucky one. So every done run's learned controller (the
``controllers`` table: a RevDE or CMA-ES run's best controller, a PPO run's final policy)
is replayed here, deterministic episodes of the run's body and physics:

- ``draws`` episodes at once in one :class:`~modbot_gym.batch.ModBotBatch` (MuJoCo's
  batched stepping, in C): draw 0 from the environment's start state, draw k with every
  hinge started k × :data:`CHAOS_RAD` rad off. Their spread is how far the gait moves by
  chaos alone;
- under the study's own integration, and under each ``--against`` integration of the
  same model (default ``rk4:0.0005``).

A CPG's or ANN's draw 0 under its own integration is the run's best fitness again (the
same episode, which the optimiser picked as its best of all); a PPO policy's is its final
policy's mean action, not its best sampled episode. So the replayed speed of a run is the
mean of its perturbed draws (1 and on), under every integration alike, and draw 0 checks
that the replay reproduces what was learned. A replay that diverges scores 0. The
replays are stored per run as they finish (the ``replays`` table), so an interrupted
replay resumes, and the report gives the verdicts that rest on final speeds once more on
the replayed speeds.

Runs done before the ``controllers`` table existed stored nothing; ``--relearn`` learns
each of them again with its seed and settings (one study run each, on one core), checks
that every evaluation comes out as stored (the same seed gives the same result), and then
stores what it learned.

Cost: a run's replays are ``draws`` 30 s episodes per integration. At 5 draws under
Euler 1 ms and RK4 0.5 ms, 22 runs of the paper's model took 8 min 10 s on one core
beside a study's two workers on a 2-core machine (22 s a run, most of it RK4's).
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from baselines import train
from baselines.study.database import Database, DatabaseError
from baselines.study.runner import RunSpec, execute_run, single_threaded
from modbot_gym.batch import ModBotBatch
from modbot_gym.cli import FieldError, check_physics, integer, parse_integration
from modbot_gym.env import ModBotEnv
from modbot_gym.model import DEFAULT_PHYSICS

__all__ = [
    "AGAINST",
    "CHAOS_RAD",
    "DRAWS",
    "ReplayPlan",
    "Trace",
    "check_integration",
    "learned_model",
    "own_integration",
    "plan",
    "policy_model",
    "relearn",
    "replay_controller",
    "replay_study",
    "run_config",
    "trace_controller",
]

#: The start offset of every hinge from one draw to the next, rad.
CHAOS_RAD = 1e-6
#: Episodes per run and integration: draw 0 and four perturbed starts.
DRAWS = 5
#: The integration replays are compared under by default.
AGAINST = ("rk4:0.0005",)


def own_integration(settings: dict) -> str:
    """The study's integration as ``integrator:timestep``, from its meta table."""
    resolved = settings.get("physics_settings") or {}
    integrator = settings.get("integrator") or resolved.get("integrator")
    timestep = settings.get("timestep") or resolved.get("timestep")
    if integrator is None or timestep is None:
        raise DatabaseError("the study's settings hold no integrator and time step")
    return f"{integrator}:{float(timestep):g}"


def check_integration(text: str, field: str = "against") -> tuple[str, float]:
    """An ``integrator:timestep`` to replay under, checked; errors name ``field``."""
    try:
        integrator, timestep, options = parse_integration(text)
    except ValueError as error:
        raise FieldError(f"{{{field}}}: {error}", field) from None
    if options:
        raise FieldError(
            f"{{{field}}} {text!r}: a replay takes integrator:timestep only, no options", field
        )
    try:
        check_physics(DEFAULT_PHYSICS, timestep, integrator)
    except FieldError as error:
        raise FieldError(f"{{{field}}} {text!r}: {error}", field) from None
    return integrator, timestep


def run_config(db: Database, key: tuple[str, str, int]) -> train.TrainConfig:
    """The :class:`~baselines.train.TrainConfig` a study's run was learned with.

    Raises:
        DatabaseError: the study has no such run.
    """
    row = db.conn.execute(
        "SELECT config FROM runs WHERE framework = ? AND robot = ? AND repetition = ?", key
    ).fetchone()
    if row is None:
        raise DatabaseError(f"{db.path} has no run {'/'.join(map(str, key))}")
    return train.TrainConfig(**json.loads(row[0]))


def policy_model(config: train.TrainConfig):
    """A model of the run's algorithm and policy whose policy takes the learned vector
    (PPO on one plain environment: only its policy is used)."""
    if config.algo == "ppo":
        params = {k: v for k, v in config.params.items() if k != "nthread"}
        config = replace(config, params={**params, "n_envs": 1, "vec_env": "dummy"})
    return train.build_model(config)


def learned_model(db: Database, key: tuple[str, str, int]) -> tuple[train.TrainConfig, Any]:
    """A done run's config, and a model of its algorithm whose policy holds what the run
    learned (:func:`policy_model` loaded with the ``controllers`` table's vector).

    Raises:
        DatabaseError: the study has no such run, or it stored no controller.
    """
    config = run_config(db, key)
    vector = db.controller(key)
    if vector is None:
        raise DatabaseError(f"{db.path}: run {'/'.join(map(str, key))} stored no controller")
    model = policy_model(config)
    model.policy.load_from_vector(vector)
    return config, model


def replay_controller(
    model,
    config: train.TrainConfig,
    integration: str,
    draws: int = DRAWS,
    threads: int = 1,
    chaos: float = CHAOS_RAD,
) -> tuple[np.ndarray, np.ndarray]:
    """``draws`` deterministic episodes of ``model``'s policy, batched.

    Args:
        model: an SB3 model whose policy holds the controller to replay.
        config: the run's config (body, physics, episode length).
        integration: ``integrator:timestep`` to run the run's physics under.
        draws: episodes; draw k starts every hinge k × ``chaos`` rad off.
        threads: MuJoCo threads of the batch.
        chaos: the start offset from one draw to the next, rad.

    Returns:
        each draw's xy displacement after the episode (m, 0 where it diverged), and
        whether it diverged.
    """
    trace = trace_controller(model, config, integration, draws, threads, chaos)
    return trace.distance[-1], trace.diverged


@dataclass(frozen=True)
class Trace:
    """The episodes of :func:`trace_controller`, at the start and after every control step.

    Attributes:
        xy: (steps + 1, draws, 2) the core's xy position less its start, m; a draw that
            diverged keeps its last finite position.
        distance: (steps + 1, draws) the core's xy distance from its start, m (0 from the
            step a draw diverged on: its score).
        alive: (steps + 1, draws) whether each draw has not diverged yet.
        qpos: (steps + 1, draws, nq) the whole state's positions (``MjData.qpos``), from
            which a frame can be rendered where the draw is alive.
        control_period: seconds from one row to the next.
    """

    xy: np.ndarray
    distance: np.ndarray
    alive: np.ndarray
    qpos: np.ndarray
    control_period: float

    @property
    def diverged(self) -> np.ndarray:
        """(draws,) whether each draw diverged."""
        return ~self.alive[-1]


def trace_controller(
    model,
    config: train.TrainConfig,
    integration: str,
    draws: int = DRAWS,
    threads: int = 1,
    chaos: float = CHAOS_RAD,
) -> Trace:
    """The episodes of :func:`replay_controller` (the same arguments), step by step."""
    integrator, timestep = check_integration(integration)
    kwargs = {**config.env_kwargs, "integrator": integrator, "timestep": timestep}
    env = ModBotEnv(config.body, **kwargs)
    core = ModBotBatch(env, draws, nthread=threads)
    offsets = chaos * np.arange(draws, dtype=np.float64)[:, None]
    core.reset(hinge_offsets=np.repeat(offsets, env.num_hinges, axis=1))
    alive = np.ones(draws, dtype=bool)
    state, start = None, np.ones(draws, dtype=bool)
    xy, distance = [core.xy - core.start_xy], [core.distance.copy()]
    living, qpos = [alive.copy()], [core.qpos.copy()]
    for _ in range(config.max_episode_steps):
        ids = np.flatnonzero(alive)
        if not ids.size:
            break
        action, state = model.policy.predict(
            core.observations(), state=state, episode_start=start, deterministic=True
        )
        start = np.zeros(draws, dtype=bool)
        result = core.step(np.asarray(action)[ids], ids)
        alive[ids[result.diverged]] = False
        xy.append(core.xy - core.start_xy)
        distance.append(core.distance.copy())
        living.append(alive.copy())
        qpos.append(core.qpos.copy())
    env.close()
    return Trace(
        np.array(xy), np.array(distance), np.array(living), np.array(qpos), core.control_period
    )


@dataclass(frozen=True)
class ReplayPlan:
    """What ``replay_study`` will do: the replays missing, and the runs it cannot replay."""

    integrations: list[str]
    missing: list[tuple[tuple[str, str, int], list[str]]]
    without_controller: list[tuple[str, str, int]]


def plan(db: Database, integrations: list[str], draws: int) -> ReplayPlan:
    """The done runs with a controller and fewer than ``draws`` replays of some integration."""
    done = [tuple(row[:3]) for row in db.run_table() if row[3] == "done"]
    stored = {i: db.replays(i) for i in integrations}
    missing, without = [], []
    for key in done:
        if db.controller(key) is None:
            without.append(key)
            continue
        todo = [i for i in integrations if len(stored[i].get(key, ((), ()))[0]) < draws]
        if todo:
            missing.append((key, todo))
    return ReplayPlan(integrations, missing, without)


def relearn(db: Database, key: tuple[str, str, int]) -> np.ndarray:
    """Learn a done run again with its seed and config, check that every evaluation is as
    stored, and store what it learned.

    Raises:
        DatabaseError: the relearned run's evaluations differ from the stored ones (then
            nothing is stored, and the study's results are not reproducible here).
    """
    config = run_config(db, key)
    stored = next(r.fitness for r in db.done_runs() if (r.framework, r.robot, r.repetition) == key)
    result = execute_run(RunSpec(*key, config))
    if len(result.fitness) != len(stored) or not np.array_equal(result.fitness, stored):
        n = min(len(result.fitness), len(stored))
        first = int(np.flatnonzero(result.fitness[:n] != stored[:n])[0]) + 1 if n else 0
        raise DatabaseError(
            f"{'/'.join(map(str, key))} learned again differs from the study's run "
            f"(first at evaluation {first or n + 1}): not stored; the versions may differ"
        )
    db.store_controller(key, result.controller)
    return result.controller


def _steps(
    db: Database, todo: ReplayPlan, draws: int, threads: int
) -> Iterator[tuple[tuple[str, str, int], str]]:
    for key, integrations in todo.missing:
        with single_threaded():
            config, model = learned_model(db, key)
            for integration in integrations:
                fitness, diverged = replay_controller(model, config, integration, draws, threads)
                db.record_replays(key, integration, fitness, diverged)
                yield key, integration


def replay_study(
    db_path: str | Path,
    against: list[str] | tuple[str, ...] = AGAINST,
    *,
    draws: int = DRAWS,
    threads: int = 1,
    relearn_missing: bool = False,
    progress: bool = True,
) -> ReplayPlan:
    """Replay every done run of a study (module docstring); resumable.

    Returns the plan it carried out. Runs without a stored controller are relearned with
    ``relearn_missing``, else left out (and listed in the plan).

    Raises:
        FieldError: a bad ``against``, ``draws`` or ``threads``, named.
        DatabaseError: the database is no study, or a relearned run differs.
    """
    integer("draws", draws, 1)
    integer("threads", threads, 1)
    for integration in against:
        check_integration(integration)
    with Database(db_path) as db:
        own = own_integration(db.settings())
        integrations = list(dict.fromkeys([own, *against]))
        todo = plan(db, integrations, draws)
        if relearn_missing and todo.without_controller:
            for key in tqdm(
                todo.without_controller, desc="relearning", unit="run", disable=not progress
            ):
                relearn(db, key)
            todo = plan(db, integrations, draws)
        steps = sum(len(i) for _, i in todo.missing)
        for _ in tqdm(
            _steps(db, todo, draws, threads),
            total=steps,
            desc="replaying",
            unit="replay",
            disable=not progress,
        ):
            pass
    return todo
