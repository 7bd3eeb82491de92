"""A study's done run, replayed: its config, a model holding what it learned, its
environment under an integration, and the episodes of draw 0 and the perturbed starts.

The episodes run at once in one :class:`~modbot_gym.batch.ModBotBatch` (MuJoCo's batched
stepping, in C, through :func:`baselines.scoring.rollout_model`): draw 0 from the
environment's start state, draws 1 to ``draws`` from the honest score's starts, every
hinge offset uniformly within ±:data:`~baselines.scoring.NOISE_RAD` rad
(:func:`~baselines.scoring.start_offsets`, seeded). :func:`replay_controller` gives each
draw's distance, :func:`trace_controller` the same episodes step by step (a
:class:`Trace`, which :mod:`baselines.study.gaits` draws). An integration is written
``integrator:timestep`` (:func:`check_integration`); the study's own is in its settings
(:func:`own_integration`), and so is each framework's where its runs have one of their
own (:func:`own_integrations`; :func:`integration_label` names such a set in one string,
and :func:`own_reading` gives the name and what to read of a study's replays under them).
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from baselines import train
from baselines.scoring import DRAWS, NOISE_RAD, SEED, rollout_model, start_offsets
from baselines.study.database import Database, DatabaseError, Integrations
from modbot_gym.cli import FieldError, check_physics, parse_integration
from modbot_gym.env import ModBotEnv
from modbot_gym.model import DEFAULT_PHYSICS
from modbot_gym.rollout import Rollout

__all__ = [
    "Trace",
    "check_integration",
    "integration_label",
    "learned_model",
    "own_integration",
    "own_integrations",
    "own_reading",
    "policy_model",
    "reading_name",
    "replay_controller",
    "replay_env",
    "run_config",
    "trace_controller",
]


def own_integration(settings: dict, framework: str | None = None) -> str:
    """The study's integration as ``integrator:timestep``, from its meta table; with
    ``framework``, that framework's runs' (under ``as-run`` the CPG's runs have a model
    of their own, and ``study run --integration`` gives one framework a step of its own).
    """
    own = settings.get(f"physics_settings/{framework}") if framework else None
    if own and own.get("integrator") and own.get("timestep"):
        return f"{own['integrator']}:{float(own['timestep']):g}"
    resolved = settings.get("physics_settings") or {}
    integrator = settings.get("integrator") or resolved.get("integrator")
    timestep = settings.get("timestep") or resolved.get("timestep")
    if integrator is None or timestep is None:
        raise DatabaseError("the study's settings hold no integrator and time step")
    return f"{integrator}:{float(timestep):g}"


def own_integrations(settings: dict, frameworks: Iterable[str]) -> dict[str, str]:
    """Each of ``frameworks``' own integration (:func:`own_integration`), by name: what
    its runs learned under, and so what they are replayed under first.

    Raises:
        DatabaseError: the study's settings hold no integrator and time step.
    """
    return {name: own_integration(settings, name) for name in frameworks}


def integration_label(integrations: Mapping[str, str], study: str | None = None) -> str:
    """One name for the integrations of :func:`own_integrations`: the integration itself
    where every framework has the same (``study`` where there is none); else ``study``
    where some framework has it (else the one most frameworks have, the first of them on
    a tie) and the frameworks of the others after it,
    ``euler:0.0005 (cpg-revde euler:0.00025)``.

    Raises:
        FieldError: ``integrations`` is empty and no ``study`` is given.
    """
    distinct = list(dict.fromkeys(integrations.values()))
    if len(distinct) == 1:
        return distinct[0]
    if not distinct:
        if study is None:
            raise FieldError("{integrations} is empty, and no study's is given", "integrations")
        return study
    main = study if study in distinct else Counter(integrations.values()).most_common(1)[0][0]
    others = ", ".join(f"{name} {i}" for name, i in integrations.items() if i != main)
    return f"{main} ({others})"


def own_reading(settings: dict, frameworks: Iterable[str]) -> tuple[str, Integrations]:
    """The replays of ``frameworks``' runs each under its own integration
    (:func:`own_integrations`): their name (:func:`integration_label`, the study's
    first) and what to read them under. Where every framework has the same, as in every
    study before frameworks had integrations of their own, both are that integration.

    Raises:
        DatabaseError: the study's settings hold no integrator and time step.
    """
    own = own_integrations(settings, frameworks)
    name = integration_label(own, own_integration(settings))
    return name, (name if len(set(own.values())) <= 1 else own)


def reading_name(settings: dict, integration: Integrations) -> str:
    """The name of replays under ``integration``: itself, or where it is one by
    framework, their :func:`integration_label` (the study's first)."""
    if isinstance(integration, str):
        return integration
    return integration_label(integration, own_integration(settings))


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
    return train.TrainConfig.from_dict(json.loads(row[0]))


def policy_model(config: train.TrainConfig):
    """A model of the run's algorithm and policy whose policy takes the learned vector
    (:func:`baselines.train.policy_model`)."""
    return train.policy_model(config)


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


def replay_env(config: train.TrainConfig, integration: str) -> ModBotEnv:
    """The run's body and physics (its environment's arguments) under ``integration``."""
    integrator, timestep = check_integration(integration)
    kwargs = {**config.env_arguments(), "integrator": integrator, "timestep": timestep}
    return ModBotEnv(config.body, **kwargs)


def _starts(draws: int, num_hinges: int, noise: float, seed: int) -> np.ndarray:
    """(draws + 1, N): draw 0 unperturbed, then the honest score's starts."""
    return np.vstack([np.zeros(num_hinges), start_offsets(draws, num_hinges, noise, seed)])


def replay_controller(
    model,
    config: train.TrainConfig,
    integration: str,
    draws: int = DRAWS,
    threads: int = 1,
    noise: float = NOISE_RAD,
    seed: int = SEED,
) -> tuple[np.ndarray, np.ndarray]:
    """Draw 0 and ``draws`` perturbed deterministic episodes of ``model``'s policy, batched.

    Args:
        model: an SB3 model whose policy holds the controller to replay.
        config: the run's config (body, physics, episode length).
        integration: ``integrator:timestep`` to run the run's physics under.
        draws: perturbed starts (:func:`baselines.scoring.start_offsets`).
        threads: MuJoCo threads of the batch.
        noise, seed: the perturbed starts' bound (rad) and seed.

    Returns:
        each draw's xy displacement after the episode (m, 0 where it diverged), draw 0
        first, and whether it diverged.
    """
    episodes, _ = _replay(model, config, integration, draws, threads, noise, seed)
    return episodes.distance, episodes.diverged


def _replay(
    model,
    config: train.TrainConfig,
    integration: str,
    draws: int,
    threads: int,
    noise: float,
    seed: int,
    record: bool = False,
) -> tuple[Rollout, float]:
    """The episodes of :func:`replay_controller` (:func:`baselines.scoring.rollout_model`)
    and their control period, s."""
    env = replay_env(config, integration)
    try:
        episodes = rollout_model(
            model,
            env,
            _starts(draws, env.num_hinges, noise, seed),
            episode_steps=config.max_episode_steps,
            nthread=threads,
            record=record,
        )
        return episodes, env.control_period
    finally:
        env.close()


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

    @classmethod
    def of(cls, episodes: Rollout, control_period: float) -> Trace:
        """The trace of recorded episodes, up to the last control step any of them ran."""
        rows = int(episodes.steps.max()) + 1
        alive = ~episodes.diverged[:, None] | (np.arange(rows) < episodes.steps[:, None])
        per_draw = {
            "xy": episodes.xy - episodes.xy[:, :1],
            "distance": episodes.distance_from_origin,
            "alive": alive,
            "qpos": episodes.qpos,
        }
        arrays = {k: np.ascontiguousarray(v[:, :rows].swapaxes(0, 1)) for k, v in per_draw.items()}
        return cls(**arrays, control_period=control_period)


def trace_controller(
    model,
    config: train.TrainConfig,
    integration: str,
    draws: int = DRAWS,
    threads: int = 1,
    noise: float = NOISE_RAD,
    seed: int = SEED,
) -> Trace:
    """The episodes of :func:`replay_controller` (the same arguments), step by step."""
    return Trace.of(*_replay(model, config, integration, draws, threads, noise, seed, True))
