"""The readings of a study's runs that the paper's claims are judged on
(:mod:`baselines.study.verdicts`), from its database: the report
(:func:`~baselines.study.report.write_report`, through
:mod:`~baselines.study.report.verdict_prose`) and the comparison of studies
(:func:`~baselines.study.report.compare.compare_studies`) both take them from here, so
each reading is judged by one code path.

- :data:`LEARNED`: the paper's measure, the best speed so far in learning
  (:func:`learned`);
- ``"replayed, <integration>"``: the final learned controllers replayed under each
  integration (:func:`replays`, :func:`replayed`), the claims on final speeds only; the
  first, the own reading, has each run under its framework's own integration, named by
  :func:`~baselines.study.episodes.own_reading` (the study's integration where every
  framework has it, else ``euler:0.0005 (cpg-revde euler:0.00025)``);
- :data:`HONEST`: the honest scores at the checkpoints (:func:`honest`);
- the honest score of a study (:func:`honest_reading`): :data:`HONEST` where it has
  checkpoint scores, else its final controllers replayed under their own integration
  from :data:`HONEST_DRAWS` or more honest starts.
"""

from __future__ import annotations

from pathlib import Path

from baselines.scoring import DRAWS
from baselines.study import verdicts
from baselines.study.data import (
    CheckpointScores,
    StudyData,
    load_checkpoint_scores,
    load_replays,
)
from baselines.study.database import Database, Integrations
from baselines.study.episodes import own_integrations, own_reading
from baselines.study.verdicts import Verdict

__all__ = [
    "HONEST",
    "HONEST_DRAWS",
    "LEARNED",
    "honest",
    "honest_draws",
    "honest_reading",
    "learned",
    "replay_integrations",
    "replayed",
    "replays",
]

#: The reading of the verdicts on the paper's own measure.
LEARNED = "learning's best"
#: The reading of the verdicts on the honest scores at the checkpoints.
HONEST = "honest, at the checkpoints"
#: The fewest perturbed starts of the honest score (``study replay``'s default) a replay
#: of the final controllers needs to stand for a study's honest score.
HONEST_DRAWS = DRAWS


def learned(data: StudyData, n_boot: int, seed: int) -> list[Verdict]:
    """The verdicts of the reading :data:`LEARNED`: every claim on the learning's best
    speeds (:func:`~baselines.study.verdicts.judge`)."""
    return verdicts.judge(data, n_boot=n_boot, seed=seed)


def replay_integrations(db_path: str | Path, data: StudyData) -> dict[str, Integrations]:
    """The study's replay readings by name, and what each is replayed under: the own
    reading first (each framework's runs under its own integration, named as
    :func:`~baselines.study.episodes.own_reading` names it) where some run was replayed
    so, then every other integration some run was replayed under, sorted. An
    integration only the frameworks whose own it is were replayed under is part of the
    own reading, not a reading of its own.

    Raises:
        DatabaseError: where runs were replayed and the study's settings name no
            integration of its own.
    """
    with Database(db_path, readonly=True) as db:
        frameworks = db.replayed_frameworks()
    if not frameworks:
        return {}
    label, spec = own_reading(data.settings, data.frameworks)
    own = own_integrations(data.settings, data.frameworks)
    owned = any(own.get(f) == i for i, names in frameworks.items() for f in names)
    readings: dict[str, Integrations] = {label: spec} if owned else {}
    for i in sorted(frameworks):
        if i != label and any(own.get(f) != i for f in frameworks[i]):
            readings[i] = i
    return readings


def replays(
    db_path: str | Path, data: StudyData, integrations: dict[str, Integrations] | None = None
) -> dict[str, StudyData | None]:
    """The study's replay readings (:func:`~baselines.study.data.load_replays`) by name,
    those of :func:`replay_integrations` (or ``integrations``, as it gives them), the own
    first; empty where no run was replayed.

    Raises:
        DatabaseError: where runs were replayed and the study's settings name no
            integration of its own.
    """
    if integrations is None:
        integrations = replay_integrations(db_path, data)
    return {name: load_replays(db_path, i) for name, i in integrations.items()}


def replayed(
    readings: dict[str, StudyData | None], n_boot: int, seed: int
) -> dict[str, list[Verdict]]:
    """The claims on final speeds (:data:`~baselines.study.verdicts.FINAL_CLAIMS`) judged
    on each replay reading of :func:`replays`, by integration; an integration with no
    robot replayed under every framework is left out."""
    return {
        i: verdicts.judge(r, n_boot=n_boot, seed=seed, claims=verdicts.FINAL_CLAIMS)
        for i, r in readings.items()
        if r is not None and r.robots
    }


def honest(
    scores: CheckpointScores, data: StudyData, n_boot: int, seed: int
) -> tuple[StudyData, list[Verdict]] | None:
    """The reading :data:`HONEST` (:func:`~baselines.study.verdicts.checkpoint_reading`)
    and its verdicts on every claim; None where no robot has scores of every framework."""
    reading = verdicts.checkpoint_reading(scores, data)
    if not reading.robots:
        return None
    return reading, verdicts.judge(reading, n_boot=n_boot, seed=seed)


def honest_draws(db_path: str | Path, integration: Integrations) -> int:
    """The fewest perturbed starts of the done runs' replays under ``integration`` (one,
    or one by framework); 0 where none was replayed so, or where some run's replays were
    started the old way (k × 1e-6 rad off, their noise and seed not recorded), which is
    no honest score."""
    with Database(db_path, readonly=True) as db:
        found = {key: f for key, (f, _) in db.replays(integration).items() if len(f) > 1}
        starts = db.replay_starts(integration)
    if not found or any(None in starts.get(key, (None, None)) for key in found):
        return 0
    return min(len(f) for f in found.values()) - 1  # draw 0 is the start state


def honest_reading(
    db_path: str | Path, data: StudyData, n_boot: int, seed: int
) -> tuple[str, list[Verdict]] | None:
    """A study's honest score as a reading, its name and its verdicts: :data:`HONEST`
    where it has checkpoint scores (:func:`honest`); otherwise ``"replayed, <its own
    integration>"`` where its final controllers were replayed so, each under its
    framework's own (named as :func:`~baselines.study.episodes.own_reading` names them),
    from :data:`HONEST_DRAWS` or more honest starts (:func:`honest_draws`; the claims on
    final speeds only); None where it has neither.

    Raises:
        DatabaseError: where the study's settings name no integration of its own.
    """
    scores = load_checkpoint_scores(db_path)
    if scores is not None:
        found = honest(scores, data, n_boot, seed)
        if found is not None:
            return HONEST, found[1]
    label, own = own_reading(data.settings, data.frameworks)
    if honest_draws(db_path, own) < HONEST_DRAWS:
        return None
    judged = replayed({label: load_replays(db_path, own)}, n_boot, seed)
    return (f"replayed, {label}", judged[label]) if label in judged else None
