"""The command line of ``python -m baselines.train``: its options, and the run they make.

:class:`TrainArgs` holds the options as they are typed (a suite robot's name, the
physics preset and its overrides, ``key:value`` strings); :meth:`TrainArgs.config`
resolves them, once, into the objects of a :class:`~baselines.train.TrainConfig`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import modbot_gym
from baselines.frameworks import ALGORITHM_NAMES, POLICIES, VALID_POLICIES, as_run
from baselines.train.config import (
    ENV_FIELDS,
    TrainConfig,
    check_framework,
    check_names_dict,
    parse_body,
    run_physics,
)
from baselines.train.params import parse_params
from modbot_gym.body import Body, BodySpecError
from modbot_gym.cli import (
    FieldError,
    Parser,
    add_options,
    choose,
    integrator_option,
    option,
    physics_option,
    timestep_option,
)


@dataclass(frozen=True)
class TrainArgs:
    """The options of ``python -m baselines.train``, one field each (CleanRL's ``Args``).

    The command line is made from these fields (:func:`modbot_gym.cli.add_options`);
    :meth:`config` resolves them into the run's :class:`TrainConfig`. ``log_dir``,
    ``video`` and ``verbose`` say where and how to run it, not what runs.
    """

    algo: str = option(help="the learner", choices=list(ALGORITHM_NAMES))
    policy: str | None = option(None, help="default: cpg, or drl for ppo", choices=list(POLICIES))
    robot: str | None = option(
        None, help=f"a suite robot, any case (default spider): {', '.join(modbot_gym.SUITE)}"
    )
    body: str | None = option(None, help="a body in the one-line notation instead of a suite robot")
    suite: str | None = option(
        None, help="a folder of body specs (zoo.generate's output): --robot names one of them"
    )
    evaluations: int = option(1000, help="30 s episodes (default 1000)")
    seed: int = option(0, help="seeds the learner and its environments (default 0)")
    physics: str = physics_option()
    timestep: float | None = timestep_option()
    integrator: str | None = integrator_option()
    max_episode_steps: int = option(
        modbot_gym.MAX_EPISODE_STEPS,
        help="control steps per evaluation (default 150 = 30 s; shorter only for smoke tests)",
    )
    params: dict[str, Any] = option(
        factory=dict,
        flag="-params",
        metavar="KEY:VALUE",
        convert=parse_params,
        help="hyperparameters, RL Zoo's syntax: f:0.7 policy_kwargs:dict(hidden_width=32) "
        "learning_rate:lin_3e-4",
    )
    env_kwargs: dict[str, Any] = option(
        factory=dict,
        metavar="KEY:VALUE",
        convert=lambda items: parse_params(items, "env_kwargs"),
        help="arguments of the environment, e.g. torque_limit:0.948 self_collision:False",
    )
    name: str | None = option(
        None, help="the run folder's name (default: the robot's, or Body-<hash>)"
    )
    log_dir: str = option("logs", help="where the run folders go (default logs)")
    video: bool = option(False, help="record the best gait at the end")
    verbose: int = option(0, help="1: print the SB3 table each generation")

    def config(self) -> TrainConfig:
        """The run these options make (:func:`make_config`).

        Raises:
            FieldError: an option no run can take, named.
        """
        return make_config(
            algo=self.algo,
            policy=self.policy,
            robot=self.robot,
            body=self.body,
            suite=self.suite,
            evaluations=self.evaluations,
            seed=self.seed,
            physics=self.physics,
            timestep=self.timestep,
            integrator=self.integrator,
            max_episode_steps=self.max_episode_steps,
            params=self.params,
            env_kwargs=self.env_kwargs,
            name=self.name,
        )


def make_config(
    *,
    algo: str,
    policy: str | None = None,
    robot: str | None = None,
    body: str | None = None,
    suite: str | None = None,
    evaluations: int = 1000,
    seed: int = 0,
    physics: str | None = None,
    timestep: float | None = None,
    integrator: str | None = None,
    max_episode_steps: int = modbot_gym.MAX_EPISODE_STEPS,
    params: dict[str, Any] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    name: str | None = None,
) -> TrainConfig:
    """The :class:`TrainConfig` of a run, from the names and values its options give: a
    suite robot's name (or a body's spec) looked up and parsed, the physics preset
    (default ``paper``)
    resolved with its overrides (``timestep``, ``integrator`` and the model's fields
    among ``env_kwargs``), the policy's as-run preset where the framework has one.

    ``python -m baselines.train`` (:meth:`TrainArgs.config`) and the study's runs
    (:func:`baselines.study.runner.train_config`) make their configurations here.

    Raises:
        FieldError: a value no run can take, named.
    """
    if physics is None:
        from modbot_gym.model import DEFAULT_PHYSICS as physics
    params = {} if params is None else params
    env_kwargs = {} if env_kwargs is None else env_kwargs
    if robot is not None and body is not None:
        raise FieldError("give {robot} or {body}, not both", "robot", "body")
    for field_name, value in (("params", params), ("env_kwargs", env_kwargs)):
        check_names_dict(field_name, value)
    robot, parsed = _body(robot, body, suite)
    for key in sorted(env_kwargs.keys() & ENV_FIELDS.keys()):
        raise FieldError(f"{{env_kwargs}} {key}: set it with {ENV_FIELDS[key]}",
                         "env_kwargs", "physics", "timestep", "integrator",
                         "max_episode_steps", "body", "robot")  # fmt: skip
    policy = policy or VALID_POLICIES.get(algo, ("cpg",))[0]
    check_framework(algo, policy)
    preset, params = as_run(policy, physics, dict(params))
    resolved, env_kwargs = run_physics(preset, timestep, integrator, env_kwargs)
    return TrainConfig(
        algo=algo,
        policy=policy,
        robot=robot,
        body=parsed,
        evaluations=evaluations,
        seed=seed,
        preset=preset,
        physics=resolved,
        max_episode_steps=max_episode_steps,
        params=params,
        env_kwargs=env_kwargs,
        name=name,
    )


def _body(robot: str | None, body: str | None, suite: str | None) -> tuple[str | None, Body]:
    """The robot's name (None for ``body``) and its body."""
    if body is not None:
        return None, parse_body(body)
    if suite is not None and not suite.strip():
        raise FieldError(f"{{suite}} {suite!r} names no folder", "suite")
    try:
        specs = modbot_gym.load_suite(suite) if suite else modbot_gym.SUITE_SPECS
    except (FileNotFoundError, ValueError) as exc:  # BodySpecError is a ValueError
        raise FieldError(f"{{suite}}: {exc}", "suite") from None
    default = "spider" if not suite else next(iter(specs))
    robot = choose(robot if robot is not None else default, specs, "robot", "robot")
    try:
        return robot, Body.parse(specs[robot])
    except BodySpecError as exc:
        raise FieldError(f"{{suite}} {suite}, {robot}.txt: {exc}", "suite") from None


def build_parser() -> Parser:
    """The command line of :class:`TrainArgs`."""
    import baselines.train

    description = baselines.train.__doc__.splitlines()[0]
    parser = Parser(prog="python -m baselines.train", description=description)
    add_options(parser, TrainArgs)
    return parser
