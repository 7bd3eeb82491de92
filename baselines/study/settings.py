"""What a study takes: its settings (:class:`StudySettings`, shared by every run and stored
in its database) and the rest of ``run_study``'s arguments, checked (:func:`check_study`).

Both raise a ``FieldError`` (a ``ValueError``) that names the field at fault; ``study
run``'s options of the same names are made from the settings' fields.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import modbot_gym
from baselines import train
from baselines.frameworks import FRAMEWORKS
from modbot_gym.cli import (
    FieldError,
    check_physics,
    choose_all,
    integer,
    integrator_option,
    option,
    parse_integration,
    physics_option,
    timestep_option,
)

__all__ = ["MAX_REPETITIONS", "MAX_WORKERS", "StudySettings", "check_study"]

#: The most repetitions of a study (the paper's 20), and workers at a time: bounds on
#: the plan made up front (10^8 repetitions would be a plan of billions of runs).
MAX_REPETITIONS = 1_000
MAX_WORKERS = 4_096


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
        env_kwargs: arguments of every run's environment (``{"torque_limit": 0.948}``);
            ``study run --env-kwargs`` parses them from ``key:value`` strings, as
            ``baselines.train --env-kwargs`` does (a sequence of such strings is parsed
            here too).
        timestep, integrator: overrides of the preset's integration (None: the preset's).
        params: hyperparameters of one framework's runs, by framework name
            (``{"cpg-revde": {"population_size": 20}}``), as ``baselines.train --params``
            takes them (a run's ``nthread`` stays 1); ``study run --params`` parses them
            from ``framework=key:value`` strings.
        integrations: one framework's integration, ``integrator:timestep``, by framework
            name (``{"cpg-revde": "euler:0.00025"}``): its runs go at it, whatever
            ``timestep`` and ``integrator`` say; ``study run --integration`` parses them
            from ``framework=integrator:timestep`` strings (a sequence of such strings is
            parsed here too).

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
    env_kwargs: dict[str, Any] = option(
        factory=dict,
        metavar="KEY:VALUE",
        convert=lambda items: train.parse_params(items, "env_kwargs"),
        help="environment arguments of every run, as train's (recorded in the settings)",
    )
    timestep: float | None = timestep_option()
    integrator: str | None = integrator_option()
    integrations: dict[str, str] = option(
        factory=dict,
        flag="--integration",
        metavar="FRAMEWORK=INTEGRATOR:TIMESTEP",
        help="one framework's integration, over --integrator and --timestep "
        "(cpg-revde=euler:0.00025)",
        group="physics",
    )

    params: dict[str, dict[str, Any]] = option(
        factory=dict,
        metavar="FRAMEWORK=KEY:VALUE",
        help="a hyperparameter of one framework's runs, as train's --params "
        "(cpg-revde=population_size:20)",
    )

    def __post_init__(self) -> None:
        integer("evaluations", self.evaluations, 1, train.MAX_EVALUATIONS + 1)
        integer("max_episode_steps", self.max_episode_steps, 1, train.LONGEST_EPISODE + 1)
        check_physics(self.physics, self.timestep, self.integrator)
        object.__setattr__(self, "integrations", _integrations(self.physics, self.integrations))
        object.__setattr__(self, "params", _framework_params(self.params))
        object.__setattr__(self, "env_kwargs", _environment_arguments(self.env_kwargs))
        if self.suite is not None:
            object.__setattr__(self, "suite", str(Path(self.suite).resolve()))
            self.robots()

    def integration(self, framework: str) -> tuple[str | None, float | None]:
        """The ``(integrator, timestep)`` overrides of ``framework``'s runs: its own of
        ``integrations`` where it has one, else ``integrator`` and ``timestep``."""
        if framework in self.integrations:
            integrator, timestep, _ = parse_integration(self.integrations[framework])
            return integrator, timestep
        return self.integrator, self.timestep

    def environment_arguments(self) -> dict[str, Any]:
        """A copy of ``env_kwargs``, for a run's configuration."""
        return dict(self.env_kwargs)

    def robots(self) -> list[str]:
        """The names of the suite's bodies (the paper's 20 without ``suite``)."""
        if self.suite is None:
            return list(modbot_gym.SUITE)
        try:
            return list(modbot_gym.load_suite(self.suite))
        except (FileNotFoundError, ValueError) as exc:  # BodySpecError is a ValueError
            raise FieldError(f"{{suite}}: {exc}", "suite") from None


def _integrations(physics: str, value: Any) -> dict[str, str]:
    """``integrations`` as a dict of ``integrator:timestep`` by framework, each checked
    and written the one way (``euler:0.00025``): a mapping, or ``framework=integration``
    strings parsed.

    Raises:
        FieldError: of ``integrations``: an item not of that form, an unknown framework,
            one named twice, or an integration no run can take.
    """
    where = "{integrations}"
    if isinstance(value, Mapping):
        items = list(value.items())
    elif isinstance(value, str) or not isinstance(value, Sequence):
        raise FieldError(
            f"{where} must be a dict, or a sequence of framework=integrator:timestep strings",
            "integrations",
        )
    else:
        items = []
        for item in value:
            framework, sep, integration = str(item).partition("=")
            if not sep:
                raise FieldError(
                    f"{where} {item!r}: write framework=integrator:timestep", "integrations"
                )
            items.append((framework, integration))
    out: dict[str, str] = {}
    for framework, integration in items:
        if framework not in FRAMEWORKS:
            raise FieldError(
                f"{where}: unknown framework {framework!r}; choose one of {', '.join(FRAMEWORKS)}",
                "integrations",
            )
        if framework in out:
            raise FieldError(f"{where}: {framework} is named twice", "integrations")
        try:
            integrator, timestep, options = parse_integration(str(integration))
        except ValueError as error:
            raise FieldError(f"{where} {framework}: {error}", "integrations") from None
        if options:
            raise FieldError(
                f"{where} {framework}={integration}: integrator:timestep only, no options",
                "integrations",
            )
        try:
            check_physics(physics, timestep, integrator)
        except FieldError as error:
            message = f"{where} {framework}={integration}: {error}"
            raise FieldError(message, "integrations") from None
        out[framework] = f"{integrator}:{timestep:g}"
    return out


def _framework_params(value: Any) -> dict[str, dict[str, Any]]:
    """``params`` as a dict of hyperparameters by framework: a mapping of framework names
    to dicts, or ``framework=key:value`` strings parsed (values as train's ``--params``).

    Raises:
        FieldError: of ``params``: an item not of that form, or an unknown framework.
    """
    where = "{params}"
    if isinstance(value, Mapping):
        items = [(name, dict(given)) for name, given in value.items() if isinstance(given, Mapping)]
        if len(items) != len(value):
            raise FieldError(f"{where} must map framework names to dicts", "params")
    elif isinstance(value, str) or not isinstance(value, Sequence):
        raise FieldError(
            f"{where} must be a dict, or a sequence of framework=key:value strings", "params"
        )
    else:
        items = []
        for item in value:
            name, sep, pair = str(item).partition("=")
            if not sep:
                raise FieldError(f"{where} {item!r}: write framework=key:value", "params")
            items.append((name, train.parse_params([pair], "params")))
    out: dict[str, dict[str, Any]] = {}
    for name, given in items:
        if name not in FRAMEWORKS:
            raise FieldError(
                f"{where}: unknown framework {name!r}; choose one of {', '.join(FRAMEWORKS)}",
                "params",
            )
        if not all(isinstance(key, str) for key in given):
            raise FieldError(f"{where} {name}: hyperparameter names must be strings", "params")
        out.setdefault(name, {}).update(given)
    return out


def _environment_arguments(value: Any) -> dict[str, Any]:
    """``env_kwargs`` as a dict: a mapping of names, or ``key:value`` strings parsed.

    Raises:
        FieldError: neither, or a value the literal parser refuses, of ``env_kwargs``.
    """
    if isinstance(value, Mapping):
        if not all(isinstance(key, str) for key in value):
            raise FieldError("{env_kwargs} must map argument names to values", "env_kwargs")
        return dict(value)
    if isinstance(value, str) or not isinstance(value, Sequence):
        raise FieldError(
            "{env_kwargs} must be a dict, or a sequence of key:value strings", "env_kwargs"
        )
    if not all(isinstance(item, str) for item in value):
        raise FieldError("{env_kwargs} must be key:value strings", "env_kwargs")
    return train.parse_params(value, "env_kwargs")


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
    for field_name in ("integrations", "params"):
        for name in getattr(settings, field_name):
            if name not in frameworks:
                raise FieldError(
                    f"{{{field_name}}} names {name}, which the study does not run "
                    f"(its frameworks: {', '.join(frameworks)})",
                    field_name,
                    "frameworks",
                )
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
