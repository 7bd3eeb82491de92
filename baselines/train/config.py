"""The configuration of one training run: what runs, as objects, each checked once.

A :class:`TrainConfig` holds the body (a :class:`~modbot_gym.body.Body`), the physics
(a :class:`~modbot_gym.model.Physics`: the preset with every override applied), the
environment's other arguments and the algorithm's settings. The command line makes one
with :meth:`TrainArgs.config <baselines.train.TrainArgs.config>`, a run folder's
``config.json`` and a study's database with :meth:`TrainConfig.from_dict`, which reads
what :meth:`TrainConfig.to_dict` writes and what ``baselines.train`` wrote before (the
physics as a preset's name among ``env_kwargs``).

Nothing is compiled to check a configuration: the environment's arguments are checked
against :class:`~modbot_gym.env.ModBotEnv`'s signature and by the checks it makes first
(:func:`~modbot_gym.arguments.validate_env_kwargs`,
:func:`~modbot_gym.arguments.frame_skip`), so that each error names its field.
"""

from __future__ import annotations

import functools
import inspect
import re
from dataclasses import dataclass, field, fields
from typing import Any

from baselines.frameworks import ALGORITHM_NAMES, VALID_POLICIES
from baselines.train.params import check_params, check_ppo_budget
from modbot_gym.arguments import frame_skip, validate_env_kwargs
from modbot_gym.body import Body, BodySpecError
from modbot_gym.cli import FieldError, check_physics, choose, integer
from modbot_gym.model import PHYSICS_PRESETS, Physics, resolve_physics

#: Environment arguments that have a field of their own, and how to set them instead.
ENV_FIELDS = {
    "physics": "{physics}",
    "timestep": "{timestep}",
    "integrator": "{integrator}",
    "max_episode_steps": "{max_episode_steps}",
    "body": "{body} or {robot}",
    "render_mode": "enjoy --video",
}
#: The environment's arguments that are fields of the model (:class:`Physics`): given
#: among ``env_kwargs`` on the command line, they are applied to the run's physics.
MODEL_FIELDS = tuple(f.name for f in fields(Physics) if f.name not in ("integrator", "timestep"))
#: A run folder's ``--name``: one plain, printable folder name (no newline, no '/', not
#: hidden).
RUN_NAME = re.compile(r"[A-Za-z0-9_+-][A-Za-z0-9_.+-]{0,99}")
#: The longest episode a run takes, control steps: an hour of 0.2 s steps (the paper's
#: is 150). A bound, so that a typo (10^14) fails here and not in a buffer's allocation.
LONGEST_EPISODE = 18_000
#: The largest budget a run takes, evaluations (the paper's is 1000).
MAX_EVALUATIONS = 1_000_000
#: The keys of a saved configuration (:meth:`TrainConfig.to_dict`); one written before
#: the physics was an object has no ``physics_settings``.
SAVED_KEYS = (
    "algo", "policy", "robot", "body", "evaluations", "seed", "physics", "physics_settings",
    "max_episode_steps", "total_timesteps", "params", "env_kwargs", "name",
)  # fmt: skip


@dataclass(frozen=True)
class TrainConfig:
    """Everything a run is made from, each field checked when made; saved as ``config.json``.

    Attributes:
        algo: the learner, one of :data:`~baselines.frameworks.ALGORITHM_NAMES`.
        policy: a policy ``algo`` trains (:data:`~baselines.frameworks.VALID_POLICIES`).
        robot: the suite robot's name, or None for a body given by its spec.
        body: the body to train.
        evaluations: the budget, episodes.
        seed: seeds the learner and its environments, in [0, 2^32).
        preset: the name of the preset that ``physics`` was made from, as recorded
            (``config.json``'s ``physics``, a study's settings); the run is made from
            ``physics`` alone.
        physics: the model and its integration, every override applied.
        max_episode_steps: control steps per episode.
        params: the algorithm's hyperparameters (:func:`~baselines.train.check_params`).
        env_kwargs: the environment's other arguments (``kp``, ``control_frequency``, ...;
            none of :data:`ENV_FIELDS` nor :data:`MODEL_FIELDS`).
        name: the run folder's name, or None for the robot's.

    Raises:
        FieldError: a field, hyperparameter or environment argument no run can take,
            named.
        TypeError: ``body`` not a :class:`Body`, or ``physics`` not a :class:`Physics`.
    """

    algo: str
    policy: str
    robot: str | None
    body: Body
    evaluations: int
    seed: int
    preset: str
    physics: Physics
    max_episode_steps: int
    params: dict[str, Any] = field(default_factory=dict)
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    name: str | None = None

    def __post_init__(self) -> None:
        check_framework(self.algo, self.policy)
        if not isinstance(self.body, Body):
            raise TypeError(f"body must be a modbot_gym.body.Body, got {self.body!r}")
        for name in ("params", "env_kwargs"):
            check_names_dict(name, getattr(self, name))
        self._check_env()
        integer("evaluations", self.evaluations, 1, MAX_EVALUATIONS + 1)
        integer("seed", self.seed, 0, 2**32)
        integer("max_episode_steps", self.max_episode_steps, 1, LONGEST_EPISODE + 1)
        check_params(self.params, self.algo, self.policy)
        if self.algo == "ppo":
            check_ppo_budget(self.evaluations, self.max_episode_steps, self.params)
        if self.name is not None and not (
            isinstance(self.name, str) and RUN_NAME.fullmatch(self.name)
        ):
            raise FieldError(
                f"{{name}} {self.name!r} must be a plain folder name: letters, digits and "
                "'_.+-', not starting with '.', at most 100 characters",
                "name",
            )

    def _check_env(self) -> None:
        """The preset's name, the physics, the other arguments, something to control."""
        if not isinstance(self.physics, Physics):
            raise TypeError(f"physics must be a Physics, got {self.physics!r}")
        if not isinstance(self.preset, str) or self.preset not in PHYSICS_PRESETS:
            raise FieldError(
                f"unknown {{preset}} {self.preset!r}; choose one of {', '.join(PHYSICS_PRESETS)}",
                "preset",
            )
        for key in self.env_kwargs:
            if key in MODEL_FIELDS:
                raise FieldError(
                    f"{{env_kwargs}} {key} is a field of the model: give it in {{physics}}",
                    "env_kwargs",
                    "physics",
                )
        check_env_kwargs(self.env_kwargs, self.physics)
        if self.body.num_hinges == 0:
            raise FieldError(
                f"the body {self.body} has no hinge: there is nothing to control", "body"
            )

    @property
    def total_timesteps(self) -> int:
        """``evaluations x max_episode_steps``: the control steps of the budget."""
        return self.evaluations * self.max_episode_steps

    def env_arguments(self) -> dict[str, Any]:
        """The keyword arguments of :class:`~modbot_gym.env.ModBotEnv` (and ``gym.make``)
        of the run, the body and episode length aside: ``physics`` and ``env_kwargs``."""
        return {"physics": self.physics, **self.env_kwargs}

    def to_dict(self) -> dict[str, Any]:
        """The configuration as plain JSON data (no NaN, no Infinity), for ``config.json``
        and a study's database; :meth:`from_dict` reads it back.

        ``body`` is its one-line spec, ``physics`` the preset's name and
        ``physics_settings`` the physics (:func:`physics_record`); ``total_timesteps`` is
        written for whoever reads the file.
        """
        return {
            "algo": self.algo,
            "policy": self.policy,
            "robot": self.robot,
            "body": str(self.body),
            "evaluations": self.evaluations,
            "seed": self.seed,
            "physics": self.preset,
            "physics_settings": physics_record(self.physics),
            "max_episode_steps": self.max_episode_steps,
            "total_timesteps": self.total_timesteps,
            "params": dict(self.params),
            "env_kwargs": dict(self.env_kwargs),
            "name": self.name,
        }

    @classmethod
    def from_dict(cls, data: Any) -> TrainConfig:
        """The configuration that :meth:`to_dict` wrote, or that ``baselines.train`` wrote
        before the physics was an object (``physics`` and its overrides among
        ``env_kwargs``, no ``physics_settings``). No model is built.

        Raises:
            TypeError: not an object of :data:`SAVED_KEYS`, or one missing.
            FieldError: a value no run can take, named.
        """
        if not isinstance(data, dict):
            raise TypeError(f"a saved configuration is a JSON object, got {data!r:.40}")
        for key in data:
            if key not in SAVED_KEYS:
                raise TypeError(f"a saved configuration has no field {key!r:.40}")
        optional = ("physics_settings", "total_timesteps", "params", "env_kwargs", "name")
        for key in SAVED_KEYS:
            if key not in data and key not in optional:
                raise TypeError(f"a saved configuration needs the field {key!r}")
        env_kwargs = data.get("env_kwargs", {})
        check_names_dict("env_kwargs", env_kwargs)
        if "physics_settings" in data:
            physics, env_kwargs = _saved_physics(data["physics_settings"]), dict(env_kwargs)
        else:  # written before: the preset and its overrides among env_kwargs
            physics, env_kwargs = _physics_before(data["physics"], env_kwargs)
        config = cls(
            **{key: data[key] for key in ("algo", "policy", "robot", "evaluations", "seed")},
            body=parse_body(data["body"]),
            preset=data["physics"],
            physics=physics,
            max_episode_steps=data["max_episode_steps"],
            params=data.get("params", {}),
            env_kwargs=env_kwargs,
            name=data.get("name"),
        )
        total = data.get("total_timesteps", config.total_timesteps)
        if total != config.total_timesteps:
            raise FieldError(
                f"{{total_timesteps}} must be evaluations x max_episode_steps = "
                f"{config.total_timesteps}, got {total!r}",
                "total_timesteps",
            )
        return config


def check_framework(algo: Any, policy: Any) -> None:
    """The algorithm, and a policy it trains.

    Raises:
        FieldError: of ``algo`` (and ``policy``).
    """
    if algo not in ALGORITHM_NAMES:
        raise FieldError(
            f"unknown {{algo}} {algo!r}; choose one of {', '.join(ALGORITHM_NAMES)}", "algo"
        )
    valid = VALID_POLICIES[algo]
    if policy not in valid:
        raise FieldError(
            f"{{algo}} {algo} cannot train {{policy}} {policy}; choose one of {', '.join(valid)}",
            "algo",
            "policy",
        )


def check_names_dict(name: str, value: Any) -> None:
    """A dict whose keys are names, or a FieldError naming ``name``."""
    if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
        raise FieldError(f"{{{name}}} must be a dict of names, got {value!r}", name)


def parse_body(spec: Any) -> Body:
    """The body of a one-line spec.

    Raises:
        FieldError: of ``body``, the parser's message.
    """
    try:
        return Body.parse(spec)
    except (BodySpecError, TypeError) as exc:
        raise FieldError(f"{{body}}: {exc}", "body") from None


@functools.cache
def _env_defaults() -> dict[str, Any]:
    """The defaults of :class:`~modbot_gym.env.ModBotEnv`'s keyword arguments."""
    from modbot_gym.env import ModBotEnv  # here: the environment imports gymnasium

    parameters = inspect.signature(ModBotEnv).parameters.values()
    return {p.name: p.default for p in parameters if p.default is not inspect.Parameter.empty}


def env_argument_names() -> set[str]:
    """The environment's keyword arguments that ``env_kwargs`` may give (the model's
    fields among them), all but those of :data:`ENV_FIELDS`."""
    return set(_env_defaults()) - set(ENV_FIELDS)


def check_env_kwargs(env_kwargs: dict[str, Any], physics: Physics | str) -> None:
    """The environment's arguments, by the checks :class:`~modbot_gym.env.ModBotEnv`
    makes before it builds anything, with ``physics`` (a preset's name: before its
    overrides are applied).

    Raises:
        FieldError: of ``env_kwargs`` (an unknown name, a close one suggested; a value
            the environment refuses), or of ``timestep`` (a control period that is not
            a whole number of the physics's time steps).
    """
    names = sorted(env_argument_names())
    for key in env_kwargs:
        if key in ENV_FIELDS:
            raise FieldError(f"{{env_kwargs}} {key}: set it with {ENV_FIELDS[key]}",
                             "env_kwargs", "max_episode_steps", "body", "robot")  # fmt: skip
        choose(key, names, "environment argument", "env_kwargs", exact=True)
    defaults = _env_defaults()
    arguments = {**defaults, **env_kwargs, "physics": physics}
    checked = inspect.signature(validate_env_kwargs).parameters
    try:
        validate_env_kwargs(**{name: arguments[name] for name in checked})
    except (TypeError, ValueError) as exc:
        raise FieldError(f"{{env_kwargs}}: {exc}", "env_kwargs") from None
    if not isinstance(physics, Physics):
        return
    try:  # the time step alone, or with the other arguments?
        frame_skip(defaults["control_frequency"], physics.timestep)
    except ValueError as exc:
        raise FieldError(f"{{timestep}}: {exc}", "timestep") from None
    try:
        frame_skip(arguments["control_frequency"], physics.timestep)
    except ValueError as exc:
        raise FieldError(f"{{env_kwargs}}: {exc}", "env_kwargs") from None


def run_physics(
    preset: Any, timestep: Any, integrator: Any, env_kwargs: dict[str, Any]
) -> tuple[Physics, dict[str, Any]]:
    """The physics of a run: ``preset`` with the time step, the integrator and the model's
    fields among ``env_kwargs`` (:data:`MODEL_FIELDS`) applied; and the other arguments.

    Raises:
        FieldError: of ``physics``, ``timestep``, ``integrator`` or ``env_kwargs``, the one
            at fault.
    """
    integration = check_physics(preset, timestep, integrator)
    check_env_kwargs(env_kwargs, preset)
    model = {key: value for key, value in env_kwargs.items() if key in MODEL_FIELDS}
    try:
        physics = resolve_physics(integration, **model)
    except (TypeError, ValueError) as exc:
        raise FieldError(f"{{env_kwargs}}: {exc}", "env_kwargs") from None
    return physics, {key: value for key, value in env_kwargs.items() if key not in MODEL_FIELDS}


def physics_record(physics: Physics) -> dict[str, Any]:
    """The physics as plain JSON data: the integration, and each field of the model that
    differs from :class:`Physics`'s default (a torque limit of none, ``math.inf``, is the
    default: no Infinity is written)."""
    out: dict[str, Any] = {"integrator": physics.integrator, "timestep": physics.timestep}
    for item in fields(Physics):
        value = getattr(physics, item.name)
        if item.name not in out and value != item.default:
            out[item.name] = value
    return out


def _saved_physics(record: Any) -> Physics:
    """The physics of :func:`physics_record`'s data."""
    if not isinstance(record, dict):
        raise TypeError(f"physics_settings must be an object of Physics's fields, got {record!r}")
    try:
        return Physics(**record)
    except ValueError as exc:
        raise FieldError(f"{{physics_settings}}: {exc}", "physics_settings") from None


def _physics_before(preset: Any, env_kwargs: dict[str, Any]) -> tuple[Physics, dict[str, Any]]:
    """The physics of a configuration written before the physics was an object: the
    preset's name among ``env_kwargs`` too, its overrides beside it."""
    kwargs = dict(env_kwargs)
    if kwargs.pop("physics", preset) != preset:
        raise FieldError(
            f"{{env_kwargs}} physics {env_kwargs['physics']!r} is not {{physics}} {preset!r}",
            "env_kwargs",
            "physics",
        )
    timestep, integrator = kwargs.pop("timestep", None), kwargs.pop("integrator", None)
    return run_physics(preset, timestep, integrator, kwargs)
