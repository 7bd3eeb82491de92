"""The numbers of the report's section "What a reviewer would check", from the database
alone, each None or empty where a study is partial (the text, which says "not reached" or
"not recorded" then, is :mod:`~baselines.study.report.reviewer_prose`):

1. The speed scale (:func:`scale`): the mean best-so-far at evaluation 580, over robots (as
   the learning curves average, :func:`~baselines.study.report.numbers.aggregate_curves`)
   and on the gecko, beside the authors' early plots (:data:`AUTHORS_EARLY`).
2. The early order (:func:`early`): each framework's mean best-so-far at evaluation
   :data:`EARLY` and the mean speed of evaluations 1 to :data:`EARLY`, and which of those
   evaluations are initialisation alone (:func:`initial_evaluations`, from the stored
   hyperparameters).
3. Luck (:func:`luck`): the best in learning against the honest replayed score under
   each run's own integration, its framework's
   (:func:`~baselines.study.report.numbers.replay_summaries`), and the kept share at the
   last checkpoint where its honest scores are stored.
4. Exploration noise (:func:`action_spreads`): the final action SD, ``exp(log_std)``, of
   every PPO run's stored policy (the ``controllers`` table, loaded as ``study replay``
   loads it).

Beyond :class:`~baselines.study.data.StudyData` they read the database, read-only: the
first evaluations' fitness, the PPO runs' stored policies and the checkpoints stored.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import modbot_gym
from baselines.frameworks import FRAMEWORKS
from baselines.study.data import CheckpointScores, ReplayedRun, StudyData
from baselines.study.database import Database
from baselines.study.episodes import own_reading, policy_model, run_config
from baselines.study.report import numbers

__all__ = [
    "AUTHORS_EARLY",
    "EARLY",
    "ActionSpread",
    "AuthorsFigures",
    "Early",
    "Luck",
    "Scale",
    "action_spreads",
    "checkpoints_stored",
    "early",
    "initial_evaluations",
    "luck",
    "scale",
]

#: The evaluation the early order is read at.
EARLY = 10


@dataclass(frozen=True)
class AuthorsFigures:
    """Mean best-so-far speeds (cm/s) of the authors' plots at one evaluation, by
    framework: the mean over robots and on the gecko."""

    evaluation: int
    over_robots: dict[str, float]
    gecko: dict[str, float]


#: The authors' code's early result plots, 580 evaluations: mean best-so-far speed over
#: robots, and on the gecko, cm/s (read off those plots; they show no ANN+RevDE).
AUTHORS_EARLY = AuthorsFigures(
    evaluation=580,
    over_robots={"cpg-revde": 9.0, "drl-ppo": 11.5},
    gecko={"cpg-revde": 9.0, "drl-ppo": 18.4},
)


# ------------------------------------------------------------------ 1. the speed scale
@dataclass(frozen=True)
class Scale:
    """A framework's mean best-so-far at the authors' evaluation (cm/s), over robots and
    on the gecko (None: no gecko run), beside the authors' figures (None: none)."""

    framework: str
    over_robots_cm_s: float
    authors_over_robots: float | None
    gecko_cm_s: float | None
    authors_gecko: float | None

    @property
    def ratio(self) -> float | None:
        """This study's speed over robots over the authors' (None: they have none)."""
        return _ratio(self.over_robots_cm_s, self.authors_over_robots)

    @property
    def gecko_ratio(self) -> float | None:
        """This study's speed on the gecko over the authors' (None: either has none)."""
        return _ratio(self.gecko_cm_s, self.authors_gecko)


def _ratio(mine: float | None, theirs: float | None) -> float | None:
    return None if mine is None or not theirs else mine / theirs


def scale(data: StudyData, aggregate: dict, authors: AuthorsFigures = AUTHORS_EARLY):
    """A :class:`Scale` per framework; None where the runs stop before the authors'
    evaluation (``aggregate``: :func:`~baselines.study.report.numbers.aggregate_curves`)."""
    if data.budget < authors.evaluation:
        return None
    at = authors.evaluation - 1
    rows = []
    for f in data.frameworks:
        gecko = data.curves.get((f, "gecko"))
        rows.append(
            Scale(f, float(aggregate[f][0][at]), authors.over_robots.get(f),
                  None if gecko is None else float(gecko.mean(axis=0)[at]), authors.gecko.get(f))
        )  # fmt: skip
    return rows


# ------------------------------------------------------------------ 2. the early order
@dataclass(frozen=True)
class Early:
    """A framework's first :data:`EARLY` evaluations: its mean best-so-far at the last of
    them and their mean speed (cm/s, over robots), and how many of its first evaluations
    are initialisation alone (None: not recorded) and what they are."""

    framework: str
    best_cm_s: float
    mean_cm_s: float
    initial: int | None
    what: str


def initial_evaluations(framework: str, settings: dict) -> tuple[int | None, str]:
    """How many of a framework's first evaluations are initialisation alone, and what
    they are, from the study's stored hyperparameters (None where they are not stored).

    A RevDE run's first ``population_size`` evaluations are its random initial
    population and a CMA-ES run's first ``popsize`` its first generation, drawn from the
    initial distribution; a PPO run's first update comes after ``n_steps`` steps in each
    of its ``n_envs`` environments, so its first ``n_envs × n_steps /
    max_episode_steps`` episodes are its initial policy's.
    """
    params = settings.get(f"hyperparameters/{framework}")
    algo = FRAMEWORKS[framework].algo
    if not params:
        return None, "hyperparameters not recorded"
    if algo == "revde" and "population_size" in params:
        return int(params["population_size"]), "random initial population"
    if algo == "cmaes" and "popsize" in params:
        return int(params["popsize"]), "first generation, from the initial distribution"
    if algo == "ppo" and {"n_steps", "n_envs"} <= set(params):
        steps, envs = int(params["n_steps"]), int(params["n_envs"])
        episodes = envs * (steps // int(settings["max_episode_steps"]))
        return episodes, (
            f"initial policy's episodes (its first update after n_steps × n_envs = "
            f"{steps} × {envs} = {steps * envs} steps, {episodes} episodes of "
            f"{settings['max_episode_steps']} steps)"
        )
    return None, "hyperparameters not recorded"


def early(db_path: str | Path, data: StudyData, aggregate: dict) -> list[Early] | None:
    """An :class:`Early` per framework; None where the runs stop before :data:`EARLY`."""
    if data.budget < EARLY:
        return None
    with Database(db_path, readonly=True) as db:
        runs = db.done_runs()
    to_speed = modbot_gym.speed_cm_s(1.0, float(data.settings["episode_seconds"]))
    first: dict[tuple[str, str], list[float]] = {}
    for run in runs:
        first.setdefault((run.framework, run.robot), []).append(run.fitness[:EARLY].mean())
    rows = []
    for f in data.frameworks:
        mean = np.mean([np.mean(first[f, r]) for r in data.robots]) * to_speed
        best = float(aggregate[f][0][EARLY - 1])
        rows.append(Early(f, best, float(mean), *initial_evaluations(f, data.settings)))
    return rows


# ------------------------------------------------------------------ 3. luck
@dataclass(frozen=True)
class Luck:
    """A framework's replayed runs under their own integration: their mean best in
    learning and honest replayed score (cm/s), the share kept, and at the last checkpoint
    with honest scores (None: none stored) its evaluation and kept share."""

    framework: str
    runs: int
    best_cm_s: float
    honest_cm_s: float
    kept: float
    checkpoint: int | None = None
    checkpoint_kept: float | None = None


def luck(
    data: StudyData,
    runs: Sequence[ReplayedRun],
    integrations: Sequence[str],
    scores: CheckpointScores | None,
) -> list[Luck]:
    """A :class:`Luck` per framework with replayed runs (``runs`` under ``integrations``,
    those of the "Learned controllers replayed" section, the study's own first; empty:
    none), with the checkpoints' honest ``scores`` where they are stored."""
    if not integrations:
        return []
    own = own_reading(data.settings, data.frameworks)[0]
    summary = numbers.replay_summaries(data.frameworks, runs, integrations)
    last: dict[str, numbers.HonestScore] = {}
    if scores is not None:
        for row in numbers.honest_scores(scores):
            if row.evaluation == scores.evaluations[-1]:
                last[row.framework] = row
    out = []
    for s in summary:
        m, c = s.under[own], last.get(s.framework)
        kept_there = c.honest_cm_s / c.learned_cm_s if c and c.learned_cm_s > 0 else None
        out.append(Luck(s.framework, s.runs, s.best_cm_s, m.replayed_cm_s, m.kept,
                        c.evaluation if c else None, kept_there))  # fmt: skip
    return out


# ------------------------------------------------------------------ 4. exploration noise
@dataclass(frozen=True)
class ActionSpread:
    """The final action SD of a PPO framework's stored policies: per run the mean over
    its hinges of ``exp(log_std)`` (rad), and the done runs that stored no policy; the
    action space's bound (rad) and the SD the policies started at."""

    framework: str
    sds: np.ndarray
    without_policy: int
    action_bound: float
    start_sd: float


def action_spreads(db_path: str | Path, data: StudyData) -> list[ActionSpread]:
    """An :class:`ActionSpread` per PPO framework with done runs (none: empty); each
    policy loaded as ``study replay`` loads it, one model per robot and settings."""
    ppo = [f for f in data.frameworks if FRAMEWORKS[f].algo == "ppo"]
    out = []
    with Database(db_path, readonly=True) as db:
        keys = [(r.framework, r.robot, r.repetition) for r in db.done_runs()]
        for f in ppo:
            models: dict[str, object] = {}
            sds, missing, bound, start = [], 0, np.nan, np.nan
            for key in (k for k in keys if k[0] == f):
                vector = db.controller(key)
                if vector is None:
                    missing += 1
                    continue
                config = run_config(db, key)
                shape = json.dumps([config.body, config.params], sort_keys=True, default=str)
                if shape not in models:
                    models[shape] = policy_model(config)
                model = models[shape]
                if not sds:
                    start = float(np.exp(model.policy.log_std.detach().cpu().numpy()).mean())
                model.policy.load_from_vector(vector)
                sds.append(float(np.exp(model.policy.log_std.detach().cpu().numpy()).mean()))
                bound = float(np.max(model.action_space.high))
            out.append(ActionSpread(f, np.array(sds), missing, bound, start))
    return out


def checkpoints_stored(db_path: str | Path) -> int:
    """The done runs' checkpoints stored (scored or not)."""
    with Database(db_path, readonly=True) as db:
        return db.checkpoint_counts()[0]
