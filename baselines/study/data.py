"""A study's done runs as arrays: every read of a study database that the report and the
verdicts make (but for the reviewer's checks', :mod:`baselines.study.report.reviewer`),
opened read-only, with the records it returns.

:func:`load` reads a database into :class:`StudyData`: best-so-far speed curves (cm/s) per
framework and robot; :func:`load_replays` the replayed speeds as such a study.
:func:`load_checkpoint_scores` reads the honest scores of the runs' checkpoints (``study
replay``) into :class:`CheckpointScores`; :func:`load_replayed_runs` each run's replays
beside its best in learning, :func:`replayed_integrations` the integrations replayed and
:func:`done_intervals` when the done runs ran. The per-robot tests on such a study
(:func:`robot_tests`, :func:`significantly_best`) are :mod:`baselines.study.significance`,
importable from here too.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import modbot_gym
from baselines.frameworks import FRAMEWORKS
from baselines.scoring import NOISE_RAD, SEED
from baselines.study import stats
from baselines.study.database import CHAOS_RAD, Database, Integrations
from baselines.study.episodes import own_reading, reading_name
from baselines.study.significance import ALPHA, RobotTest, robot_tests, significantly_best

__all__ = [
    "ALPHA",
    "CheckpointScores",
    "ReplayScore",
    "ReplayedRun",
    "RobotTest",
    "StudyData",
    "checkpoints",
    "done_intervals",
    "done_loads",
    "load",
    "load_checkpoint_scores",
    "load_replayed_runs",
    "load_replays",
    "replayed_integrations",
    "robot_tests",
    "significantly_best",
]


@dataclass(frozen=True)
class StudyData:
    """The done runs of a database as best-so-far speed curves (cm/s).

    Attributes:
        frameworks: those with done runs, in :data:`~baselines.frameworks.FRAMEWORKS` order.
        robots: robots with a done run of every framework, in suite order.
        left_out: robots with done runs of some frameworks only (per-robot figures only).
        budget: evaluations per curve: the study's budget, or the shortest run if shorter.
        curves: (framework, robot) -> (repetitions, budget) best-so-far speed, cm/s.
        num_params: (framework, robot) -> controller parameters.
        settings: the database's meta table.
        versions: the distinct version sets of the runs.
        seconds: (framework, robot) -> each done run's worker seconds, where recorded.
        diverged: (framework, robot) -> evaluations within the budget that scored exactly
            0, which only a diverged simulation does (the environment's rule).
        measure: what a run's final value is, in words (for the verdicts' texts).
        learning: whether ``curves`` are learning curves; False for a replay reading
            (:func:`load_replays`), whose one "evaluation" is a replayed speed, so the
            verdicts judge only what rests on final speeds.
        learned_for: the evaluations the runs learned for: ``budget`` for learning curves
            (the default), the replayed runs' budget for a replay reading.
        evaluations: the evaluation each column of ``curves`` stands for, where the
            curves are at checkpoints only (the honest checkpoint reading,
            :func:`baselines.study.verdicts.checkpoint_reading`); empty (the default):
            column i is evaluation i + 1.
    """

    frameworks: list[str]
    robots: list[str]
    left_out: list[str]
    budget: int
    curves: dict[tuple[str, str], np.ndarray]
    num_params: dict[tuple[str, str], int]
    settings: dict[str, Any]
    versions: list[dict[str, str]]
    seconds: dict[tuple[str, str], list[float]] = field(default_factory=dict)
    diverged: dict[tuple[str, str], int] = field(default_factory=dict)
    measure: str = ""
    learning: bool = True
    learned_for: int = 0
    evaluations: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        if not self.measure:
            object.__setattr__(self, "measure", f"best speed after {self.budget} evaluations")
        if not self.learned_for:
            object.__setattr__(self, "learned_for", self.budget)

    def final(self, framework: str, robot: str) -> np.ndarray:
        """Each repetition's best speed within the budget."""
        return self.curves[framework, robot][:, -1]

    def efficacy(self, framework: str, robot: str) -> float:
        return float(self.final(framework, robot).mean())


def _to_speed(settings: dict[str, Any]) -> float:
    """cm/s per m of fitness (a run's distance in its episode) in a study of ``settings``."""
    return modbot_gym.speed_cm_s(1.0, float(settings["episode_seconds"]))


def _order(grouped: dict[tuple[str, str], Any]) -> tuple[list[str], list[str], list[str]]:
    """The frameworks (in FRAMEWORKS order), the robots with all of them and the robots
    with some only (suite order) of (framework, robot) keys."""
    frameworks = [name for name in FRAMEWORKS if any(key[0] == name for key in grouped)]
    suite_order = {name: index for index, name in enumerate(modbot_gym.SUITE)}
    found = sorted({key[1] for key in grouped}, key=lambda r: (suite_order.get(r, 1e9), r))
    robots = [r for r in found if all((f, r) in grouped for f in frameworks)]
    return frameworks, robots, [r for r in found if r not in robots]


def load(db_path: str | Path) -> StudyData:
    """Read the done runs of a study database (opened read-only: a report never writes)."""
    with Database(db_path, readonly=True) as db:
        settings = db.settings()
        runs = db.done_runs()
        versions = db.versions()
    if not runs:
        raise ValueError(f"{db_path} holds no done runs")
    budget = min([int(settings["evaluations"]), *(len(run.fitness) for run in runs)])
    to_speed = _to_speed(settings)
    grouped: dict[tuple[str, str], list] = {}
    for run in runs:
        grouped.setdefault((run.framework, run.robot), []).append(run)
    frameworks, robots, left_out = _order(grouped)
    curves = {
        key: stats.best_so_far(np.stack([run.fitness[:budget] for run in group])) * to_speed
        for key, group in grouped.items()
    }
    num_params = {
        key: int(np.median([run.num_params for run in group])) for key, group in grouped.items()
    }
    seconds = {
        key: [run.seconds for run in group if run.seconds is not None]
        for key, group in grouped.items()
    }
    diverged = {
        key: int(sum(np.count_nonzero(run.fitness[:budget] == 0) for run in group))
        for key, group in grouped.items()
    }
    return StudyData(
        frameworks=frameworks,
        robots=robots,
        left_out=left_out,
        budget=budget,
        curves=curves,
        num_params=num_params,
        settings=settings,
        versions=versions,
        seconds=seconds,
        diverged=diverged,
    )


def _starts(kinds: list[tuple[float | None, int | None]]) -> str:
    """How replays of these ``(noise, seed)`` were started, in words."""

    def one(noise: float | None) -> str:
        return f"k × {CHAOS_RAD:g} rad off" if noise is None else f"within ±{noise:g} rad"

    counts: dict[str, int] = {}
    for noise, _ in kinds:
        counts[one(noise)] = counts.get(one(noise), 0) + 1
    if len(counts) == 1:
        return next(iter(counts))
    return "mixed: " + ", ".join(f"{n} runs {text}" for text, n in counts.items())


def load_replays(db_path: str | Path, integration: Integrations) -> StudyData | None:
    """The study's replayed runs under ``integration`` (one, or one by framework,
    :func:`~baselines.study.episodes.own_reading`) as a study of one "evaluation" each: a
    run's value is the mean speed of its perturbed draws (draw 1 and on, cm/s; a diverged
    draw counts 0), :mod:`baselines.study.replay`. None where no run was replayed so.

    Only the verdicts on final speeds apply to it
    (:data:`~baselines.study.verdicts.FINAL_CLAIMS`); ``diverged`` counts diverged draws.
    Its ``measure`` says how the perturbed starts were drawn: the honest score's (within
    ±noise rad) or, for replays stored before, k × 1e-6 rad off, or both where a replay
    has not finished replacing the one before.
    """
    with Database(db_path, readonly=True) as db:
        settings = db.settings()
        replays = db.replays(integration)
        starts = db.replay_starts(integration)
        runs = {(r.framework, r.robot, r.repetition): r for r in db.done_runs()}
        versions = db.versions()
    replays = {key: found for key, found in replays.items() if len(found[0]) > 1}
    if not replays:
        return None
    draws = min(len(fitness) for fitness, _ in replays.values())
    to_speed = _to_speed(settings)
    # (framework, robot) -> each run's (replayed speed, diverged draws, parameters)
    grouped: dict[tuple[str, str], list[tuple[float, int, int]]] = {}
    for key in sorted(replays):
        fitness, diverged = replays[key]
        grouped.setdefault(key[:2], []).append(
            (
                float(np.mean(fitness[1:draws])) * to_speed,
                int(np.count_nonzero(diverged[1:draws])),
                runs[key].num_params,
            )
        )
    frameworks, robots, left_out = _order(grouped)
    return StudyData(
        frameworks=frameworks,
        robots=robots,
        left_out=left_out,
        budget=1,
        curves={key: np.array([[v] for v, _, _ in group]) for key, group in grouped.items()},
        num_params={
            key: int(np.median([n for _, _, n in group])) for key, group in grouped.items()
        },
        settings=settings,
        versions=versions,
        diverged={key: sum(b for _, b, _ in group) for key, group in grouped.items()},
        measure=(
            f"replayed speed ({reading_name(settings, integration)}, mean of {draws - 1} "
            "perturbed starts, "
            f"{_starts([starts[key] for key in replays])})"
        ),
        learning=False,
        learned_for=min(
            [int(settings["evaluations"]), *(len(runs[key].fitness) for key in replays)]
        ),
    )


def replayed_integrations(db_path: str | Path) -> list[str]:
    """The integrations some done run was replayed under (``study replay``), sorted."""
    with Database(db_path, readonly=True) as db:
        return list(db.replay_counts()[0])


def done_intervals(db_path: str | Path) -> list[tuple[float, float]]:
    """Each done run's (start, finish) on its worker's clock, where recorded."""
    with Database(db_path, readonly=True) as db:
        return db.done_intervals()


def done_loads(db_path: str | Path) -> list[dict]:
    """Each done run's worker load (cores, load averages at its start and end), where
    recorded (:func:`baselines.study.worker.machine_load`)."""
    with Database(db_path, readonly=True) as db:
        return db.done_loads()


@dataclass(frozen=True)
class ReplayScore:
    """A run's replays under one integration (cm/s): draw 0 from the start state, the mean
    of the perturbed draws (draw 1 and on), how many of those diverged, and how many."""

    draw0_cm_s: float
    replayed_cm_s: float
    diverged: int
    draws: int


@dataclass(frozen=True)
class ReplayedRun:
    """A done run replayed: its best speed within ``budget`` in learning (cm/s) and its
    replays by integration."""

    framework: str
    robot: str
    repetition: int
    best_cm_s: float
    under: dict[str, ReplayScore]


def load_replayed_runs(
    db_path: str | Path, integrations: Sequence[str] | Mapping[str, Integrations], budget: int
) -> list[ReplayedRun]:
    """The done runs replayed under every one of ``integrations``, in key order: their
    names, or by name what they are (one integration, or one by framework: the own
    reading's, :func:`~baselines.study.episodes.own_reading`); ``under`` is by name."""
    if not isinstance(integrations, Mapping):
        integrations = {i: i for i in integrations}
    with Database(db_path, readonly=True) as db:
        to_speed = _to_speed(db.settings())
        found = {name: db.replays(i) for name, i in integrations.items()}
        best = {(r.framework, r.robot, r.repetition): r.fitness[:budget].max()
                for r in db.done_runs()}  # fmt: skip
    keys = sorted(set.intersection(*(set(found[i]) for i in integrations)))
    runs = []
    for key in keys:
        under = {}
        for i in integrations:
            fitness, diverged = found[i][key]
            under[i] = ReplayScore(
                fitness[0] * to_speed,
                float(np.mean(fitness[1:])) * to_speed,
                int(np.count_nonzero(diverged[1:])),
                len(fitness) - 1,
            )
        runs.append(ReplayedRun(*key, best[key] * to_speed, under))
    return runs


@dataclass(frozen=True)
class CheckpointScores:
    """The runs' checkpoints scored honestly (``study replay``): learning curves that rest
    on no lucky episode, read from the ``checkpoint_replays`` table.

    Attributes:
        integration: the name of the integration they were replayed under (by
            default each run's own, :func:`~baselines.study.episodes.own_reading`).
        evaluations: the checkpoints, ascending; the runs read have a score at each.
        draws: the perturbed starts each score is the mean of (the fewest stored).
        noise, seed: how those starts were drawn (:func:`baselines.scoring.start_offsets`).
        honest: (framework, robot) -> (repetitions, checkpoints) each run's score at each
            checkpoint: the mean speed of its perturbed draws, cm/s (a diverged draw 0).
        learned: (framework, robot) -> (repetitions, checkpoints) each run's best speed so
            far in learning at those evaluations, cm/s: what the paper's curves show.
        diverged: (framework, robot) -> (checkpoints,) diverged draws over the repetitions.
    """

    integration: str
    evaluations: tuple[int, ...]
    draws: int
    noise: float
    seed: int
    honest: dict[tuple[str, str], np.ndarray]
    learned: dict[tuple[str, str], np.ndarray]
    diverged: dict[tuple[str, str], np.ndarray]


def load_checkpoint_scores(
    db_path: str | Path,
    integration: Integrations | None = None,
    *,
    noise: float = NOISE_RAD,
    seed: int = SEED,
) -> CheckpointScores | None:
    """The honest scores of the done runs' checkpoints under ``integration`` (one, or one
    by framework; default each run's own, its framework's) from starts of ``noise`` and
    ``seed``; None where none was replayed so.

    The checkpoints are those that some run has a score of; a run without a score at one
    of them (a replay that has not finished) is left out.
    """
    with Database(db_path, readonly=True) as db:
        if not db.checkpoint_counts()[1]:
            return None  # nothing replayed (and a study of old may not name its integration)
        settings = db.settings()
        done = db.done_runs()
        if not integration:
            frameworks = [f for f in FRAMEWORKS if any(r.framework == f for r in done)]
            integration = own_reading(settings, frameworks)[1]
        replays = {
            key: found
            for key, found in db.checkpoint_replays(integration).items()
            if found[2:] == (noise, seed) and len(found[0]) > 1
        }
        fitness = {(r.framework, r.robot, r.repetition): r.fitness for r in done}
    if not replays:
        return None
    evaluations = tuple(sorted({key[3] for key in replays}))
    runs = sorted(
        {key[:3] for key in replays}
        - {key[:3] for key in replays for e in evaluations if (*key[:3], e) not in replays}
    )
    if not runs:
        return None
    draws = min(len(replays[(*run, e)][0]) - 1 for run in runs for e in evaluations)
    to_speed = _to_speed(settings)
    honest: dict[tuple[str, str], list[list[float]]] = {}
    learned: dict[tuple[str, str], list[list[float]]] = {}
    diverged: dict[tuple[str, str], np.ndarray] = {}
    for run in runs:
        found = [replays[(*run, e)] for e in evaluations]
        honest.setdefault(run[:2], []).append(
            [float(f[1 : draws + 1].mean()) * to_speed for f, *_ in found]
        )
        best = stats.best_so_far(fitness[run])
        learned.setdefault(run[:2], []).append([best[e - 1] * to_speed for e in evaluations])
        blew = np.array([np.count_nonzero(d[1 : draws + 1]) for _, d, *_ in found])
        diverged[run[:2]] = diverged.get(run[:2], 0) + blew
    return CheckpointScores(
        integration=reading_name(settings, integration),
        evaluations=evaluations,
        draws=draws,
        noise=noise,
        seed=seed,
        honest={key: np.array(rows) for key, rows in honest.items()},
        learned={key: np.array(rows) for key, rows in learned.items()},
        diverged=diverged,
    )


def checkpoints(budget: int) -> tuple[int, int, int]:
    """The boxplots' evaluations: 200, 600, 1000, or 20%, 60%, 100% of a smaller budget."""
    if budget >= 1000:
        return 200, 600, 1000
    return max(1, round(0.2 * budget)), max(1, round(0.6 * budget)), budget
