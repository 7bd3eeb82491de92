"""What the study's runs learned, replayed: under their own integration and under others.

    python -m baselines.study replay --db study.sqlite                  # + rk4:0.0005
    python -m baselines.study replay --db study.sqlite --against rk4:0.00025 --draws 30
    python -m baselines.study replay --db study.sqlite --relearn         # older runs too

A study's fitness is what each run found while it learned, under the study's integration.
An optimiser may find gaits that lean on that integration's error, and a chaotic gait's
best episode may be a lucky one. So every done run's learned controller (the
``controllers`` table: a RevDE or CMA-ES run's best controller, a PPO run's final policy)
is replayed here, deterministic episodes of the run's body and physics:

- ``draws`` perturbed starts and draw 0 at once in one
  :class:`~modbot_gym.batch.ModBotBatch` (MuJoCo's batched stepping, in C, through
  :func:`baselines.scoring.rollout_model`): draw 0 from the environment's start state, draws
  1 to ``draws`` from the honest score's starts, every hinge offset uniformly within
  ±:data:`~baselines.scoring.NOISE_RAD` rad (:func:`~baselines.scoring.start_offsets`,
  seeded). The mean speed of draws 1 and on is the controller's score, as
  :func:`baselines.evaluate` gives it;
- under its own integration, the one it learned under: its framework's
  (:func:`~baselines.study.episodes.own_integration`; the study's, unless its framework
  has one of its own, as the CPG's runs under ``--physics as-run`` or a framework given
  ``study run --integration``), stored under that integration's name; and under each
  ``--against`` integration of the same model (default ``rk4:0.0005``), every run alike;
- and, under its own integration, every checkpoint the run stored (what it had
  learned by evaluation 100, 200, 600 and 1000, the ``checkpoints`` table): its learning
  curve scored so, without learning again (``checkpoint_replays``). A checkpoint that is
  the run's learned controller itself takes that replay.

A CPG's or ANN's draw 0 under its own integration is the run's best fitness again (the
same episode, which the optimiser picked as its best of all); a PPO policy's is its final
policy's mean action, not its best sampled episode. So the replayed speed of a run is the
mean of its perturbed draws (1 and on), under every integration alike, and draw 0 checks
that the replay reproduces what was learned. A replay that diverges scores 0. The
replays are stored per run as they finish (the ``replays`` table, with the ``noise`` and
``seed`` of their starts), so an interrupted replay resumes, and the report gives the
verdicts that rest on final speeds once more on the replayed speeds. Replays stored
before the starts were the honest score's (draw k every hinge k × :data:`CHAOS_RAD` rad
off; noise and seed NULL) still load and report as what they are; a run whose replays
are not of the asked noise, seed and number of draws is replayed again, in their place.

Runs done before the ``controllers`` table existed stored nothing; ``--relearn`` learns
each of them again with its seed and settings (one study run each, on one core), checks
that every evaluation comes out as stored (the same seed gives the same result), and then
stores what it learned (its checkpoints and population too). Runs done before the
``checkpoints`` table existed have no checkpoints to replay.

The episodes themselves (a run's model, environment and batch of draws) are
:mod:`baselines.study.episodes`; this module plans what a database lacks, relearns, and
stores.

Cost: a run's replays are ``draws`` + 1 30 s episodes per integration and checkpoint. At
5 draws under Euler 1 ms and RK4 0.5 ms, 22 runs of the paper's model took 8 min 10 s on
one core beside a study's two workers on a 2-core machine (22 s a run, most of it RK4's);
MuJoCo's share grows with the draws, so 20 draws and 4 checkpoints should make that about
4 and then 2 times more, some 3 min a run (estimated from those figures, not timed).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from baselines.frameworks import FRAMEWORKS
from baselines.scoring import DRAWS, MAX_DRAWS, NOISE_RAD, SEED
from baselines.study.database import CHAOS_RAD, Database, DatabaseError, Integrations
from baselines.study.episodes import (
    Trace,
    check_integration,
    integration_label,
    learned_model,
    own_integration,
    own_integrations,
    policy_model,
    replay_controller,
    replay_env,
    run_config,
    trace_controller,
)
from baselines.study.worker import RunSpec, execute_run, single_threaded
from modbot_gym.cli import FieldError, integer

__all__ = [
    "AGAINST",
    "CHAOS_RAD",
    "DRAWS",
    "NOISE_RAD",
    "ReplayPlan",
    "Trace",
    "check_integration",
    "learned_model",
    "own_integration",
    "own_integrations",
    "plan",
    "policy_model",
    "relearn",
    "replay_controller",
    "replay_env",
    "replay_study",
    "run_config",
    "trace_controller",
]

#: The integration replays are compared under by default.
AGAINST = ("rk4:0.0005",)


@dataclass(frozen=True)
class ReplayPlan:
    """What ``replay_study`` will do: the replays missing (per run, the integrations; and
    per run, the checkpoints' evaluations, replayed under its own integration), and the
    runs it cannot replay.

    Attributes:
        integrations: every integration some run is replayed under: the runs' own (the
            study's first), then the others.
        missing: per run, the integrations it lacks replays under.
        without_controller: the done runs that stored no controller.
        checkpoints: per run, the evaluations of its checkpoints that lack replays.
        own: each framework's own integration (of the done runs' frameworks).
        label: the runs' own integrations in one name
            (:func:`~baselines.study.episodes.integration_label`): the study's where
            they all share it.
    """

    integrations: list[str]
    missing: list[tuple[tuple[str, str, int], list[str]]]
    without_controller: list[tuple[str, str, int]]
    checkpoints: list[tuple[tuple[str, str, int], list[int]]] = field(default_factory=list)
    own: dict[str, str] = field(default_factory=dict)
    label: str = ""

    @property
    def steps(self) -> int:
        """The batches of replays to run."""
        return sum(len(i) for _, i in self.missing) + sum(len(e) for _, e in self.checkpoints)


def _current(stored: tuple | None, draws: int, noise: float, seed: int) -> bool:
    """Whether stored replays (fitness, diverged, noise, seed) are at least ``draws``
    perturbed starts of ``noise`` and ``seed``."""
    return stored is not None and len(stored[0]) > draws and stored[2:] == (noise, seed)


def plan(
    db: Database,
    integrations: list[str],
    draws: int,
    noise: float = NOISE_RAD,
    seed: int = SEED,
    frameworks: Sequence[str] | None = None,
) -> ReplayPlan:
    """The done runs with a controller and fewer than ``draws`` perturbed starts of
    ``noise`` and ``seed`` replayed under its own integration (its framework's,
    :func:`~baselines.study.episodes.own_integration`) or under one of
    ``integrations``, and the stored checkpoints with fewer under their run's own; of
    the runs of ``frameworks`` only, where given.

    Raises:
        DatabaseError: the study's settings name no integration of its own.
    """
    done = [
        tuple(row[:3])
        for row in db.run_table()
        if row[3] == "done" and (frameworks is None or row[0] in frameworks)
    ]
    order = {name: k for k, name in enumerate(FRAMEWORKS)}
    frameworks = sorted({key[0] for key in done}, key=lambda f: (order.get(f, len(order)), f))
    settings = db.settings()
    study, own = own_integration(settings), own_integrations(settings, frameworks)
    owns = sorted(set(own.values()), key=lambda i: (i != study, i)) or [study]
    every = list(dict.fromkeys([*owns, *integrations]))
    stored = {i: _stored(db, i) for i in every}
    missing, without = [], []
    for key in done:
        if db.controller(key) is None:
            without.append(key)
            continue
        asked = dict.fromkeys([own[key[0]], *integrations])
        todo = [i for i in asked if not _current(stored[i].get(key), draws, noise, seed)]
        if todo:
            missing.append((key, todo))
    replayed = db.checkpoint_replays(own)
    checkpoints: dict[tuple[str, str, int], list[int]] = {}
    for *key, evaluation in db.stored_checkpoints():
        if frameworks is not None and key[0] not in frameworks:
            continue
        if not _current(replayed.get((*key, evaluation)), draws, noise, seed):
            checkpoints.setdefault(tuple(key), []).append(evaluation)
    label = integration_label(own, study)
    return ReplayPlan(every, missing, without, list(checkpoints.items()), own, label)


def _study_frameworks(db: Database, frameworks: str | Sequence[str]) -> list[str]:
    """``frameworks`` (a list, or ``"a,b"``) checked against the study's runs.

    Raises:
        FieldError: of ``frameworks``: one the study has no runs of, named with the choices.
    """
    names = frameworks.split(",") if isinstance(frameworks, str) else list(frameworks)
    present = list(dict.fromkeys(row[0] for row in db.run_table()))
    for name in names:
        if name not in present:
            raise FieldError(
                f"{{frameworks}}: the study has no runs of {name!r}; it has {', '.join(present)}",
                "frameworks",
            )
    return names


def _stored(
    db: Database, integration: Integrations
) -> dict[tuple[str, str, int], tuple[np.ndarray, np.ndarray, float | None, int | None]]:
    """Every done run's replays under ``integration`` (one, or by framework): fitness,
    diverged, noise, seed."""
    starts = db.replay_starts(integration)
    return {key: (*found, *starts[key]) for key, found in db.replays(integration).items()}


def relearn(db: Database, key: tuple[str, str, int]) -> np.ndarray:
    """Learn a done run again with its seed and config, check that every evaluation is as
    stored, and store what it learned (its controller, checkpoints and population).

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
    db.store_learned(key, result.controller, result.checkpoints, result.population)
    return result.controller


def _steps(
    db: Database, todo: ReplayPlan, draws: int, threads: int, noise: float, seed: int
) -> Iterator[tuple[tuple[str, str, int], str | int]]:
    """Replay and store what ``todo`` lists, run by run; yields each batch's run and its
    integration (or checkpoint's evaluation)."""
    integrations = dict(todo.missing)
    evaluations = dict(todo.checkpoints)
    stored_own = _stored(db, todo.own)
    starts = {"noise": noise, "seed": seed}
    for key in dict.fromkeys([*integrations, *evaluations]):
        own = todo.own[key[0]]
        with single_threaded():
            config = run_config(db, key)
            model = policy_model(config)
            learned = db.controller(key)
            # the replays under the own integration of each vector, to reuse
            scored: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
            up_to_date = learned is not None and own not in integrations.get(key, [])
            if up_to_date and key in stored_own:
                fitness, diverged, *_ = stored_own[key]
                scored[learned.tobytes()] = fitness[: draws + 1], diverged[: draws + 1]
            for integration in integrations.get(key, []):
                model.policy.load_from_vector(learned)
                found = replay_controller(model, config, integration, draws, threads, **starts)
                db.record_replays(key, integration, *found, **starts)
                if integration == own:
                    scored[learned.tobytes()] = found
                yield key, integration
            vectors = db.checkpoints(key)
            for evaluation in evaluations.get(key, []):
                vector = vectors[evaluation]
                found = scored.get(vector.tobytes())
                if found is None:
                    model.policy.load_from_vector(vector)
                    found = replay_controller(model, config, own, draws, threads, **starts)
                    scored[vector.tobytes()] = found
                db.record_checkpoint_replays(key, evaluation, own, *found, **starts)
                yield key, evaluation


def replay_study(
    db_path: str | Path,
    against: list[str] | tuple[str, ...] = AGAINST,
    *,
    draws: int = DRAWS,
    threads: int = 1,
    noise: float = NOISE_RAD,
    seed: int = SEED,
    relearn_missing: bool = False,
    progress: bool = True,
    frameworks: Sequence[str] | None = None,
) -> ReplayPlan:
    """Replay every done run of a study, and its checkpoints (module docstring); resumable.

    Returns the plan it carried out. Runs without a stored controller are relearned with
    ``relearn_missing``, else left out (and listed in the plan). With ``frameworks``
    only their runs are replayed (under ``--physics as-run`` RK4 does not hold the CPG
    runs' damping: ``against=["rk4:0.0005"], frameworks=["ann-revde", "drl-ppo"]``).

    Raises:
        FieldError: a bad ``against``, ``draws``, ``threads``, ``noise``, ``seed`` or
            ``frameworks`` (one the study has no runs of), named.
        DatabaseError: the database is no study, or a relearned run differs.
    """
    integer("draws", draws, 2, MAX_DRAWS + 1)
    integer("threads", threads, 1, 1025)  # MuJoCo's thread pool, one per core at most
    integer("seed", seed, 0)
    if not isinstance(noise, int | float) or isinstance(noise, bool) or not 0 <= noise < np.inf:
        raise FieldError(f"{{noise}} must be a finite number of rad >= 0, got {noise!r}", "noise")
    for integration in against:
        check_integration(integration)
    with Database(db_path) as db:
        if frameworks is not None:
            frameworks = _study_frameworks(db, frameworks)
        integrations = list(dict.fromkeys(against))
        todo = plan(db, integrations, draws, noise, seed, frameworks)
        if relearn_missing and todo.without_controller:
            for key in tqdm(
                todo.without_controller, desc="relearning", unit="run", disable=not progress
            ):
                relearn(db, key)
            todo = plan(db, integrations, draws, noise, seed, frameworks)
        for _ in tqdm(
            _steps(db, todo, draws, threads, noise, seed),
            total=todo.steps,
            desc="replaying",
            unit="replay",
            disable=not progress,
        ):
            pass
    return todo
