"""Train one of the paper's frameworks on one robot, with a run folder and TensorBoard.

    python -m baselines.train --algo revde --policy cpg              # CPG + RevDE, spider
    python -m baselines.train --algo revde --policy ann --robot gecko
    python -m baselines.train --algo ppo --robot snake --video       # DRL + PPO
    python -m baselines.train --algo cmaes --policy cpg --body "C[F:H0-B0,Bk:H0-B0]"
    python -m baselines.train --algo revde --policy cpg -params population_size:20 f:0.7
    python -m baselines.train --algo revde --env-kwargs torque_limit:0.948013269

The budget is exactly ``--evaluations`` 30 s episodes (the paper's 1000; a diverged one
counts as one): RevDE runs 34 generations, PPO 100 updates of 10 episodes (a budget
that is not a whole number of PPO updates is refused). ``-params`` and ``--env-kwargs``
take RL Zoo's ``key:value`` syntax. Before it starts, the run prints its estimated wall
time; Ctrl-C (or SIGTERM) saves the best so far and marks ``config.json`` incomplete.
Each run writes
``<log-dir>/<algo>_<policy>/<Name>_<N>/`` (the robot's name, ``Body-<hash>`` for a
custom body, or ``--name``):

=====================  =====================================================
file                   what it holds
=====================  =====================================================
``config.json``        the command line, every resolved hyperparameter and
                       environment argument, and what ran (``ran``)
``model.zip``          the final model, loadable by the algorithm's ``load``
``best_params.npy``    the best parameter vector found
``checkpoints/``       ``evaluation_<n>.npy``: the controller learned by evaluation n,
                       for n of 100, 200, 600, 1000 within the budget and the budget
                       (RevDE, CMA-ES: the best so far; PPO: its policy after that
                       update), each written as it is reached
``population.npz``     RevDE, CMA-ES: the search's final population, ``params``
                       (k, P) and ``fitness`` (m; CMA-ES: its mean, fitness NaN)
``evaluations.csv``    every evaluation: index, timestep, fitness (m, cm/s),
                       each row on disk as the evaluation ends
``progress.csv``       the SB3 logger's table, one row per generation/update
``events.out.*``       TensorBoard: ``fitness/*``, ``fitness_by_evaluation/*``,
                       ``train/*`` (PPO), the HParams tab, the best gait (--video)
``best_gait.gif``      with ``--video``: the best controller's episode
=====================  =====================================================

``python -m baselines.enjoy --run <folder>`` replays the best controller. Every file but
SB3's logger's is written whole or not at all (a file beside, renamed over it) and never
through a link (:mod:`modbot_gym.files`); the run folder itself is new, made by
``mkdir``, so nothing can be planted in it beforehand.
"""

from __future__ import annotations

import ast
import hashlib
import json
import math
import os
import re
import signal
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import modbot_gym
from baselines.frameworks import ALGORITHM_NAMES, POLICIES, VALID_POLICIES, algorithm, as_run
from baselines.video import replay, tensorboard_video, write_video
from modbot_gym.body import Body, BodySpecError
from modbot_gym.cli import (
    ArgumentError,
    FieldError,
    Interrupted,
    Parser,
    accepted_names,
    add_options,
    check_physics,
    choose,
    command,
    from_args,
    integer,
    integrator_option,
    option,
    physics_option,
    signal_of,
    sigterm_as_ctrl_c,
    timestep_option,
)
from modbot_gym.env import ModBotEnv
from modbot_gym.files import make_folder, write_file

#: PPO's ``-params vec_env:...``: its environments in one MuJoCo batch (the default; with
#: ``nthread:K`` MuJoCo threads, 0 = every core), one after another in this process, or
#: one process each (SB3's ``DummyVecEnv``, ``SubprocVecEnv``).
VEC_ENVS = ("batched", "dummy", "subproc")


#: The run folder's folder of controllers at the checkpoints, one ``evaluation_<n>.npy``
#: each (:func:`checkpoint_path`).
CHECKPOINT_DIR = "checkpoints"
#: The run folder's file of the black-box search's final population.
POPULATION_FILE = "population.npz"


#: Environment arguments that have a field of their own, and how to set them instead.
ENV_FIELDS = {
    "physics": "{physics}",
    "timestep": "{timestep}",
    "integrator": "{integrator}",
    "max_episode_steps": "{max_episode_steps}",
    "body": "{body} or {robot}",
    "render_mode": "enjoy --video",
}
#: A run folder's ``--name``: one plain, printable folder name (no newline, no '/', not
#: hidden).
RUN_NAME = re.compile(r"[A-Za-z0-9_+-][A-Za-z0-9_.+-]{0,99}")
#: PPO's hyperparameters that choose its environments rather than go to ``PPO``.
PPO_ENV_PARAMS = ("n_envs", "vec_env", "nthread")


@dataclass(frozen=True)
class TrainConfig:
    """Everything a run is made from, checked when made; saved as ``config.json``.

    :meth:`TrainArgs.config` makes one from the command line's options (a suite robot's
    name, the physics overrides, ``key:value`` strings). ``env_kwargs`` are the
    environment's arguments, ``physics`` (and any ``timestep``/``integrator``) among
    them; ``total_timesteps`` is ``evaluations x max_episode_steps``.

    Raises:
        FieldError: a field, hyperparameter or environment argument no run can take,
            named (the algorithm's hyperparameters by :func:`check_params`).
    """

    algo: str
    policy: str
    robot: str | None
    body: str
    evaluations: int
    seed: int
    physics: str
    max_episode_steps: int
    total_timesteps: int
    params: dict[str, Any] = field(default_factory=dict)
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    name: str | None = None

    def __post_init__(self) -> None:
        body = self._check_framework()
        for name in ("params", "env_kwargs"):
            _check_names_dict(name, getattr(self, name))
        object.__setattr__(self, "env_kwargs", {"physics": self.physics, **self.env_kwargs})
        self._check_env(body)
        self._check_budget()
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

    def _check_framework(self) -> Body:
        """The algorithm, a policy it trains, and the body (returned, parsed)."""
        if self.algo not in ALGORITHM_NAMES:
            raise FieldError(
                f"unknown {{algo}} {self.algo!r}; choose one of {', '.join(ALGORITHM_NAMES)}",
                "algo",
            )
        valid = VALID_POLICIES[self.algo]
        if self.policy not in valid:
            raise FieldError(
                f"{{algo}} {self.algo} cannot train {{policy}} {self.policy}; choose one of "
                f"{', '.join(valid)}",
                "algo",
                "policy",
            )
        try:
            return Body.parse(self.body)
        except (BodySpecError, TypeError) as exc:
            raise FieldError(f"{{body}}: {exc}", "body") from None

    def _check_budget(self) -> None:
        """Whole numbers of evaluations and steps, a 32-bit seed, the timesteps they make."""
        integer("evaluations", self.evaluations, 1, MAX_EVALUATIONS + 1)
        integer("seed", self.seed, 0, 2**32)
        integer("max_episode_steps", self.max_episode_steps, 1, LONGEST_EPISODE + 1)
        if self.total_timesteps != self.evaluations * self.max_episode_steps:
            raise FieldError(
                f"{{total_timesteps}} must be evaluations x max_episode_steps = "
                f"{self.evaluations * self.max_episode_steps}, got {self.total_timesteps!r}",
                "total_timesteps",
            )

    def _check_env(self, body: Body) -> None:
        """The environment's arguments: known names, values it takes, something to control."""
        kwargs = self.env_kwargs
        if kwargs["physics"] != self.physics:
            raise FieldError(
                f"{{env_kwargs}} physics {kwargs['physics']!r} is not {{physics}} {self.physics!r}",
                "env_kwargs",
                "physics",
            )
        check_physics(self.physics, kwargs.get("timestep"), kwargs.get("integrator"))
        names = accepted_names(ModBotEnv) - {"self", "body", *ENV_FIELDS}
        for key in kwargs:
            if key in ENV_FIELDS and key not in ("physics", "timestep", "integrator"):
                raise FieldError(f"{{env_kwargs}} {key}: set it with {ENV_FIELDS[key]}",
                                 "env_kwargs", "max_episode_steps", "body", "robot")  # fmt: skip
            if key not in ENV_FIELDS:
                choose(key, sorted(names), "environment argument", "env_kwargs", exact=True)
        try:  # its documented TypeError or ValueError, naming the argument
            ModBotEnv(body, **kwargs).close()
        except (TypeError, ValueError) as exc:
            integration = {k: v for k, v in kwargs.items() if k in ("physics", "timestep")}
            try:  # the time step alone, or with the other arguments?
                ModBotEnv(body, **integration).close()
            except ValueError:
                raise FieldError(f"{{timestep}}: {exc}", "timestep") from None
            raise FieldError(f"{{env_kwargs}}: {exc}", "env_kwargs") from None
        if body.num_hinges == 0:
            raise FieldError(
                f"the body {self.body} has no hinge: there is nothing to control", "body"
            )


def _check_names_dict(name: str, value: Any) -> None:
    """A dict whose keys are names, or a FieldError naming ``name``."""
    if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
        raise FieldError(f"{{{name}}} must be a dict of names, got {value!r}", name)


def _literal(node: ast.expr) -> Any:
    """A Python literal, where ``dict(key=value, ...)`` counts as one (RL Zoo's syntax)."""
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict":
        if node.args or any(k.arg is None for k in node.keywords):
            raise ValueError("dict() takes keyword arguments only here")
        return {k.arg: _literal(k.value) for k in node.keywords}
    if isinstance(node, ast.List | ast.Tuple):
        items = [_literal(e) for e in node.elts]
        return items if isinstance(node, ast.List) else tuple(items)
    if isinstance(node, ast.Dict):
        return {_literal(k): _literal(v) for k, v in zip(node.keys, node.values)}
    return ast.literal_eval(node)


def parse_value(raw: str) -> Any:
    """A ``-params``/``--env-kwargs`` value in RL Zoo's syntax.

    Python literals (``0.7``, ``[64, 64]``, ``None``, ``"text"``), ``dict(key=value)``
    of literals, and anything else as the string itself: ``lin_3e-4`` stays a string
    here, and :func:`build_model` turns it into a linear schedule (RL Zoo's meaning).
    """
    try:
        return _literal(ast.parse(raw.strip(), mode="eval").body)
    except (ValueError, SyntaxError, TypeError):
        return raw


#: The scalar hyperparameters checked before a model is made: (types, lowest, highest,
#: lowest excluded); a float must also be finite. The highest of the counts bound the
#: memory and time of a run (a population of 10^8 CPGs is 14 GB before it starts), so
#: that a typo fails here. Others go to the algorithm as they are, which checks them
#: when the model is made (:func:`train`).
PARAM_CHECKS: dict[str, tuple[tuple[type, ...], float, float, bool]] = {
    "population_size": ((int,), 3, 10_000, False),
    "f": ((int, float), -math.inf, math.inf, False),
    "cr": ((int, float), 0.0, 1.0, False),
    "popsize": ((int,), 3, 10_000, False),  # pycma's least, mirrors aside
    "sigma0": ((int, float), 0.0, math.inf, True),
    "n_eval_episodes": ((int,), 1, 1_000, False),
    "nthread": ((int,), 0, 1_024, False),
    "batched": ((bool,), 0, 1, False),
    "verbose": ((int,), 0, 2, False),
    "n_envs": ((int,), 1, 1_024, False),
    "n_steps": ((int,), 1, 1_000_000, False),
    "batch_size": ((int,), 2, 10_000_000, False),
    "n_epochs": ((int,), 1, 10_000, False),
    "gamma": ((int, float), 0.0, 1.0, False),
    "gae_lambda": ((int, float), 0.0, 1.0, False),
    "clip_range": ((int, float), 0.0, math.inf, True),
    "ent_coef": ((int, float), 0.0, math.inf, False),
    "vf_coef": ((int, float), 0.0, math.inf, False),
    "max_grad_norm": ((int, float), 0.0, math.inf, True),
    "learning_rate": ((int, float), 0.0, math.inf, True),
}
#: The longest episode a run takes, control steps: an hour of 0.2 s steps (the paper's
#: is 150). A bound, so that a typo (10^14) fails here and not in a buffer's allocation.
LONGEST_EPISODE = 18_000
#: The largest budget a run takes, evaluations (the paper's is 1000).
MAX_EVALUATIONS = 1_000_000


#: The hyperparameters that are dicts of keyword arguments.
DICT_PARAMS = ("policy_kwargs", "cma_options")


def param_names(algo: str, policy: str) -> tuple[list[str], set[str] | None]:
    """The hyperparameters ``algo`` takes (its class's keyword arguments, PPO's
    :data:`PPO_ENV_PARAMS` too), and the ``policy_kwargs`` names of its ``policy``
    (None: any)."""
    cls = algorithm(algo)
    names = accepted_names(cls) or set()
    names -= {"policy", "env", "seed"}  # given by the run
    names |= set(PPO_ENV_PARAMS) if algo == "ppo" else set()
    policy_names = accepted_names(cls.policy_aliases[POLICIES[policy]])
    if policy_names is not None:
        policy_names -= {"observation_space", "action_space", "lr_schedule"}
    return sorted(n for n in names if not n.startswith("_")), policy_names


def check_params(params: dict[str, Any], algo: str, policy: str) -> None:
    """Refuse a hyperparameter ``algo`` does not take (a close match suggested), or a
    known one of the wrong type or out of range, in one line.

    Raises:
        FieldError: of ``params``.
    """
    names, policy_names = param_names(algo, policy)
    label = f"{algorithm(algo).__name__} hyperparameter"
    for key, value in params.items():
        choose(key, names, label, "params", exact=True)
        if key in DICT_PARAMS and not isinstance(value, dict):
            raise FieldError(
                f"{{params}} {key}:{value!r} must be a dict, e.g. {key}:{{}}", "params"
            )
        if key == "bounds" and value is not None:
            _check_bounds(value)
        if key == "device":
            _check_device(value)
        if key in SCHEDULE_KEYS and isinstance(value, str):
            resolve_schedules({key: value})
            continue
        if key not in PARAM_CHECKS:
            continue
        types, low, high, open_low = PARAM_CHECKS[key]
        is_bool = isinstance(value, bool)
        if (is_bool and bool not in types) or not isinstance(value, types):
            kinds = " or ".join(t.__name__ for t in types)
            article = "an" if kinds[0] in "aeiou" else "a"
            raise FieldError(f"{{params}} {key}:{value!r} must be {article} {kinds}", "params")
        if isinstance(value, float) and not math.isfinite(value):
            raise FieldError(f"{{params}} {key}:{value!r} must be finite", "params")
        if not is_bool and not (low <= value <= high and not (open_low and value == low)):
            bound = f"{'>' if open_low else '>='} {low}" + (
                f" and <= {high}" if high < math.inf else ""
            )
            raise FieldError(f"{{params}} {key}:{value!r} must be {bound}", "params")
    _check_option_names(params, policy_names)
    if algo == "ppo":
        vec_env = params.get("vec_env", "batched")
        if vec_env not in VEC_ENVS:
            raise FieldError(
                f"{{params}} vec_env:{vec_env}; choose one of {', '.join(VEC_ENVS)}", "params"
            )
        if params.get("nthread", 0) != 0 and vec_env != "batched":
            raise FieldError(
                f"{{params}} nthread: only with vec_env:batched, not {vec_env}", "params"
            )


def _check_bounds(value: Any) -> None:
    """``bounds``: two finite numbers, the low one first."""
    numbers = (
        isinstance(value, tuple | list)
        and len(value) == 2
        and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
    )
    if not numbers or not all(math.isfinite(v) for v in value) or not value[0] < value[1]:
        raise FieldError(
            f"{{params}} bounds:{value!r} must be (low, high), two finite numbers with "
            "low < high, or None",
            "params",
        )


def _check_device(value: Any) -> None:
    """``device``: ``"auto"`` or a device torch knows (``"cpu"``, ``"cuda:0"``)."""
    import torch

    try:
        if value != "auto":
            torch.device(value)
    except (RuntimeError, TypeError):
        raise FieldError(
            f"{{params}} device:{value!r} is no torch device; give 'auto', 'cpu' or 'cuda'",
            "params",
        ) from None


def _check_option_names(params: dict[str, Any], policy_names: set[str] | None) -> None:
    """The names inside ``policy_kwargs`` (the policy's) and ``cma_options`` (pycma's,
    less the two that the optimiser's seeding sets)."""
    if policy_names is not None:
        for name in params.get("policy_kwargs") or {}:
            choose(name, sorted(policy_names), "policy_kwargs name", "params", exact=True)
    if params.get("cma_options"):
        import cma  # here: only a run with cma_options needs it

        names = sorted(set(cma.CMAOptions()) - {"seed", "randn"})
        for name in params["cma_options"]:
            if name in ("popsize", "bounds"):  # arguments of CMAES: checked there
                raise FieldError(
                    f"{{params}} cma_options {name}: set it with -params {name}:...", "params"
                )
            choose(name, names, "cma_options name", "params", exact=True)


def parse_params(items: Sequence[str], field: str = "params") -> dict[str, Any]:
    """``key:value`` pairs (RL Zoo's ``StoreDict``), values by :func:`parse_value`.

    Raises:
        FieldError: of ``field``, for an item that is not ``key:value``.
    """
    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition(":")
        if not sep or not key:
            raise FieldError(f"{{{field}}} wants key:value, got {item!r}", field)
        out[key] = parse_value(raw)
    return out


#: Hyperparameters that RL Zoo reads as schedules: ``lin_<x>`` decays linearly from x to 0.
SCHEDULE_KEYS = ("learning_rate", "clip_range", "clip_range_vf")


def resolve_schedules(params: dict[str, Any]) -> dict[str, Any]:
    """``lin_<x>`` values of :data:`SCHEDULE_KEYS` as SB3 linear schedules from x to 0."""
    out = dict(params)
    for key in SCHEDULE_KEYS:
        value = out.get(key)
        if isinstance(value, str):
            kind, _, initial = value.partition("_")
            try:
                start = float(initial)
            except ValueError:
                start = None
            if kind != "lin" or start is None:
                raise FieldError(
                    f"{{params}} {key}:{value}: a schedule is lin_<initial value>", "params"
                )
            from stable_baselines3.common.utils import LinearSchedule

            out[key] = LinearSchedule(start, 0.0, 1.0)
    return out


def check_ppo_budget(evaluations: int, episode_steps: int, params: dict[str, Any]) -> None:
    """Refuse a budget PPO cannot run as exactly ``evaluations`` episodes in whole updates.

    An update collects ``n_envs x n_steps`` steps, which is ``n_envs x n_steps /
    episode_steps`` whole episodes only if ``n_steps`` is a multiple of the episode.

    Raises:
        FieldError: of ``params`` (``n_steps``) or ``evaluations``.
    """
    from baselines.ppo import PAPER_N_ENVS

    n_envs = int(params.get("n_envs", PAPER_N_ENVS))
    n_steps = int(params.get("n_steps", episode_steps))
    if n_steps % episode_steps:
        raise FieldError(
            f"{{params}} n_steps:{n_steps} is not a whole number of {episode_steps}-step episodes",
            "params",
        )
    per_update = n_envs * n_steps // episode_steps
    if evaluations % per_update:
        lower = evaluations // per_update * per_update
        choices = " or ".join(str(n) for n in (lower, lower + per_update) if n > 0)
        raise FieldError(
            f"{{evaluations}} {evaluations}: PPO runs {per_update} episodes per update "
            f"({n_envs} environments x {n_steps // episode_steps}), so give a multiple of "
            f"{per_update}: {choices}",
            "evaluations",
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
        """The run these options make: the robot's body looked up, the physics overrides
        among the environment's arguments.

        Raises:
            FieldError: an option no run can take, named.
        """
        if self.robot is not None and self.body is not None:
            raise FieldError("give {robot} or {body}, not both", "robot", "body")
        for name in ("params", "env_kwargs"):
            _check_names_dict(name, getattr(self, name))
        robot, body = self._body()
        for key in sorted(self.env_kwargs.keys() & ENV_FIELDS.keys()):
            raise FieldError(f"{{env_kwargs}} {key}: set it with {ENV_FIELDS[key]}",
                             "env_kwargs", "physics", "timestep", "integrator",
                             "max_episode_steps", "body", "robot")  # fmt: skip
        policy = self.policy or VALID_POLICIES.get(self.algo, ("cpg",))[0]
        physics, params = as_run(policy, self.physics, dict(self.params))
        overrides = {"timestep": self.timestep, "integrator": self.integrator}
        env_kwargs = {"physics": physics}
        env_kwargs |= {key: value for key, value in overrides.items() if value is not None}
        return TrainConfig(
            algo=self.algo,
            policy=policy,
            robot=robot,
            body=body,
            evaluations=self.evaluations,
            seed=self.seed,
            physics=physics,
            max_episode_steps=self.max_episode_steps,
            total_timesteps=_product(self.evaluations, self.max_episode_steps),
            params=params,
            env_kwargs={**env_kwargs, **self.env_kwargs},
            name=self.name,
        )

    def _body(self) -> tuple[str | None, str]:
        """The robot's name (None for ``body``) and its body's spec."""
        if self.body is not None:
            try:
                return None, str(Body.parse(self.body))
            except (BodySpecError, TypeError) as exc:
                raise FieldError(f"{{body}}: {exc}", "body") from None
        if self.suite is not None and not self.suite.strip():
            raise FieldError(f"{{suite}} {self.suite!r} names no folder", "suite")
        try:
            specs = modbot_gym.load_suite(self.suite) if self.suite else modbot_gym.SUITE_SPECS
        except (FileNotFoundError, ValueError) as exc:  # BodySpecError is a ValueError
            raise FieldError(f"{{suite}}: {exc}", "suite") from None
        default = "spider" if not self.suite else next(iter(specs))
        robot = choose(self.robot if self.robot is not None else default, specs, "robot")
        try:
            return robot, str(Body.parse(specs[robot]))
        except BodySpecError as exc:
            raise FieldError(f"{{suite}} {self.suite}, {robot}.txt: {exc}", "suite") from None


def _product(evaluations: Any, steps: Any) -> Any:
    """``evaluations x steps`` where both are integers (else TrainConfig names the one)."""
    numbers = all(isinstance(v, int) and not isinstance(v, bool) for v in (evaluations, steps))
    return evaluations * steps if numbers else None


def build_parser() -> Parser:
    """The command line of :class:`TrainArgs`."""
    parser = Parser(prog="python -m baselines.train", description=__doc__.splitlines()[0])
    add_options(parser, TrainArgs)
    return parser


def run_name(config: TrainConfig) -> str:
    """``--name``, else the robot's name (``Spider``), else ``Body-<8 hex of the spec>``."""
    if config.name is not None:
        return config.name
    if config.robot is not None:
        return config.robot.capitalize()
    return "Body-" + hashlib.sha1(config.body.encode()).hexdigest()[:8]


def new_run_dir(log_dir: str | Path, config: TrainConfig) -> Path:
    """``<log_dir>/<algo>_<policy>/<Robot>_<N>``, N one more than any run there already."""
    parent = make_folder(Path(log_dir) / f"{config.algo}_{config.policy}")
    prefix = run_name(config) + "_"
    taken = [
        int(p.name[len(prefix) :])
        for p in parent.glob(prefix + "*")
        if p.name[len(prefix) :].isdigit()
    ]
    number = max(taken, default=0) + 1
    while True:  # mkdir without exist_ok claims the number even against a parallel run
        run = parent / f"{prefix}{number}"
        try:
            run.mkdir()
            return run
        except FileExistsError:
            number += 1


def make_env(config: TrainConfig, render_mode: str | None = None) -> gym.Env:
    return gym.make(
        "ModBot-v0",
        body=config.body,
        max_episode_steps=config.max_episode_steps,
        render_mode=render_mode,
        **config.env_kwargs,
    )


def build_model(config: TrainConfig, *, replay: bool = False):
    """The algorithm of a config (checked when it was made), on a fresh environment.

    With ``replay``, a model whose policy is the run's but which is only to replay a
    learned vector (:func:`policy_model`).
    """
    params = resolve_schedules(config.params)
    if config.algo != "ppo":
        algo = algorithm(config.algo)
        return algo(POLICIES[config.policy], make_env(config), seed=config.seed, **params)
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    from baselines.ppo import PAPER_N_ENVS, make_paper_ppo, make_vec_env_for
    from baselines.vec_env import ModBotVecEnv

    vec_envs = {"batched": ModBotVecEnv, "dummy": DummyVecEnv, "subproc": SubprocVecEnv}
    if replay:  # one plain environment and the smallest rollout PPO takes (2 steps)
        params = {k: v for k, v in params.items() if k not in PPO_ENV_PARAMS}
        params |= {"n_envs": 1, "vec_env": "dummy", "n_steps": 2, "batch_size": 2}
    n_envs = int(params.pop("n_envs", PAPER_N_ENVS))
    vec_env = params.pop("vec_env", "batched")
    nthread = params.pop("nthread", 0)
    # One episode per environment per update, two minibatches per epoch: the paper's
    # 150 and 750 at full-length episodes and 10 environments.
    params.setdefault("n_steps", config.max_episode_steps)
    params.setdefault("batch_size", n_envs * params["n_steps"] // 2)
    env = make_vec_env_for(
        Body.parse(config.body),
        n_envs=n_envs,
        seed=config.seed,
        vec_env_cls=vec_envs[vec_env],
        env_kwargs={**config.env_kwargs, "max_episode_steps": config.max_episode_steps},
        nthread=nthread,
    )
    return make_paper_ppo(env, seed=config.seed, **params)


def checked_model(config: TrainConfig, *, replay: bool = False):
    """:func:`build_model`, where the algorithm's and its policy's own refusals of the
    hyperparameters (pycma's too) are one line.

    Raises:
        FieldError: of ``params``, the algorithm's message's first line.
    """
    try:
        return build_model(config, replay=replay)
    except (ValueError, TypeError, RuntimeError, AssertionError, OverflowError) as exc:
        message = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise FieldError(
            f"{{params}}: {algorithm(config.algo).__name__} refuses them: {message}", "params"
        ) from None


def policy_model(config: TrainConfig):
    """A model of the config's algorithm whose policy is that of its runs, to replay a
    learned vector in (``model.policy.load_from_vector``): for PPO, one plain
    environment and a two-step rollout, whatever the run's (a run of one-step episodes
    trained with a batch that one environment cannot fill)."""
    return checked_model(config, replay=True)


def hyperparameters(model: Any) -> dict[str, Any]:
    """The model's hyperparameters (its ``hyperparameters()``) and ``num_params``, each a
    bool, number, string or None, for config.json, TensorBoard's HParams and a study."""
    out = {
        **model.hyperparameters(),
        "num_params": sum(p.numel() for p in model.policy.parameters()),
    }
    return {
        k: (v if isinstance(v, bool | int | float | str) or v is None else str(v))
        for k, v in out.items()
    }


def time_control_step(config: TrainConfig) -> float:
    """Seconds of one control step of one simulation of the config's body and physics.

    The second of two steps on a fresh environment: the first pays for warming up.
    """
    env = make_env(config).unwrapped
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    env.step(action)
    start = time.perf_counter()
    env.step(action)
    step = time.perf_counter() - start
    env.close()
    return step


def estimate_seconds(config: TrainConfig, model: Any) -> tuple[float, float]:
    """Estimated wall time of a run, s, and the control step it is scaled from, s.

    One control step of one simulation (:func:`time_control_step`) is scaled to the
    run's timesteps over the simulations that run at once: every core for batched
    evaluation, one per environment process for PPO's ``SubprocVecEnv``, else one.
    Simulation only: PPO's updates add about a quarter.
    """
    from stable_baselines3.common.vec_env import SubprocVecEnv

    from baselines.black_box import BlackBoxAlgorithm

    step = time_control_step(config)
    cores = os.cpu_count() or 1
    if isinstance(model, BlackBoxAlgorithm):
        parallel = cores if model.evaluator is not None else 1
    else:
        venv = model.get_env()
        parallel = min(cores, venv.num_envs) if isinstance(venv, SubprocVecEnv) else 1
    return step * config.total_timesteps / max(parallel, 1), step


def duration(seconds: float) -> str:
    """``42 s``, ``3.5 min`` or ``2.1 h``."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    return f"{seconds / 60:.1f} min" if seconds < 5400 else f"{seconds / 3600:.1f} h"


def deterministic_speed(model: Any, config: TrainConfig, best: np.ndarray) -> float:
    """Speed of one deterministic episode of the best parameters, cm/s: what enjoy replays."""
    model.policy.load_from_vector(best)
    env = make_env(config)
    info, _ = replay(model, env)
    env.close()
    return float(info["speed_cm_s"])


def checkpoint_path(run: Path, evaluation: int) -> Path:
    """The controller of a run folder at checkpoint ``evaluation``."""
    return run / CHECKPOINT_DIR / f"evaluation_{evaluation}.npy"


def write_checkpoint(run: Path, evaluation: int, vector: np.ndarray) -> None:
    """``checkpoints/evaluation_<n>.npy``, atomically."""
    write_file(checkpoint_path(run, evaluation), lambda file: np.save(file, vector))


def write_best_params(run: Path, vector: np.ndarray) -> None:
    """``best_params.npy``, atomically."""
    write_file(run / "best_params.npy", lambda file: np.save(file, vector))


def write_population(run: Path, model: Any) -> None:
    """``population.npz`` of a black-box search (:meth:`BlackBoxAlgorithm.population
    <baselines.black_box.BlackBoxAlgorithm.population>`), atomically; nothing for PPO or
    before the first generation."""
    from baselines.black_box import BlackBoxAlgorithm

    found = model.population() if isinstance(model, BlackBoxAlgorithm) else None
    if found is not None:
        params, fitness = found
        write_file(
            run / POPULATION_FILE, lambda file: np.savez(file, params=params, fitness=fitness)
        )


def write_config(run: Path, config: TrainConfig, hparams: dict[str, Any], ran: dict) -> None:
    """``config.json``: the command line, the config, the hyperparameters and what ran."""
    written = {"config": asdict(config), "hyperparameters": hparams, "argv": sys.argv, "ran": ran}
    write_file(run / "config.json", json.dumps(written, indent=2))


def train(
    config: TrainConfig, log_dir: str | Path = "logs", *, video: bool = False, verbose: int = 0
) -> Path:
    """Run one training as configured; returns the run folder.

    Ctrl-C, or SIGTERM while it learns (:func:`sigterm_as_ctrl_c`), ends the run
    cleanly: the best parameters so far and the model are saved, ``config.json`` says
    ``"complete": false, "status": "interrupted"``, and :class:`Interrupted` (exit
    status 130 for Ctrl-C, 143 for SIGTERM, from the command line) is raised after one
    line.
    """
    from stable_baselines3.common.callbacks import CallbackList, ProgressBarCallback
    from stable_baselines3.common.logger import HParam, configure

    from baselines.black_box import BlackBoxAlgorithm
    from baselines.callbacks import FitnessLogger, ProgressLines, checkpoint_evaluations

    model = checked_model(config)
    estimate, step = estimate_seconds(config, model)
    print(
        f"estimated wall time: {duration(estimate)} for {config.total_timesteps} control "
        f"steps (one took {1000 * step:.1f} ms here; simulation only)",
        flush=True,
    )
    try:
        run = new_run_dir(log_dir, config)
    except OSError as exc:
        raise ArgumentError(f"--log-dir {log_dir}: {exc.strerror or exc}") from None
    model.set_logger(configure(str(run), ["csv", "tensorboard"] + (["stdout"] if verbose else [])))
    hparams = hyperparameters(model)
    # "running" until the end: a killed run's folder says so
    write_config(run, config, hparams, {"complete": False, "status": "running"})
    episode_seconds = config.max_episode_steps * model.get_env().get_attr("control_period")[0]
    (run / CHECKPOINT_DIR).mkdir()
    fitness_log = FitnessLogger(
        run / "evaluations.csv",
        episode_seconds,
        max_evaluations=config.evaluations,
        checkpoints=checkpoint_evaluations(config.evaluations),
        on_checkpoint=lambda evaluation, vector: write_checkpoint(run, evaluation, vector),
    )
    model.logger.record(
        "hparams",
        HParam(
            {**hparams, "algo": config.algo, "policy": config.policy, "seed": config.seed},
            {"fitness/best_so_far": 0.0},
        ),
        exclude=("stdout", "log", "json", "csv"),
    )
    # a bar on a terminal; in a log file (or a pipe) a plain line every 10 s
    progress = ProgressBarCallback() if sys.stdout.isatty() else ProgressLines(fitness_log)
    callbacks = CallbackList([fitness_log, progress])
    start = time.perf_counter()
    interrupted: signal.Signals | None = None  # the signal that ended the run early
    try:
        with sigterm_as_ctrl_c():
            model.learn(config.total_timesteps, callback=callbacks)
    except KeyboardInterrupt as exc:
        interrupted = signal_of(exc)
        callbacks.on_training_end()  # closes evaluations.csv and the progress bar
    write_file(run / "model.zip", model.save)  # SB3's save and ours take a binary file
    write_population(run, model)
    best, best_fitness = fitness_log.best_parameters, fitness_log.best_so_far
    ran: dict[str, Any] = {
        "complete": interrupted is None,
        "status": "complete" if interrupted is None else "interrupted",
        "evaluations": fitness_log.count,
        "timesteps": int(model.num_timesteps),
        "seconds": round(time.perf_counter() - start, 1),
    }
    if best is None:  # interrupted before the first evaluation finished
        write_config(run, config, hparams, ran)
        raise Interrupted(
            f"interrupted before any evaluation finished; {run} holds model.zip",
            interrupted,
            "train",
        )
    write_best_params(run, best)
    sampled = fitness_log.speed(best_fitness)
    ran["best_speed_cm_s"] = sampled
    if interrupted is not None:
        write_config(run, config, hparams, ran)
        raise Interrupted(
            f"interrupted after {fitness_log.count} of {config.evaluations} evaluations: "
            f"best so far {sampled:.3f} cm/s saved in {run} (config.json marks it incomplete)",
            interrupted,
            "train",
        )
    speed = deterministic_speed(model, config, best)
    ran["deterministic_speed_cm_s"] = speed
    model.logger.record("eval/deterministic_speed_cm_s", speed)
    model.logger.record("eval/best_sampled_speed_cm_s", sampled)
    model.logger.dump(step=model.num_timesteps)
    if video:
        record_best(model, config, run, best)
    write_config(run, config, hparams, ran)
    elapsed = time.perf_counter() - start
    if isinstance(model, BlackBoxAlgorithm):  # deterministic: the best is what enjoy replays
        result = f"best speed {speed:.3f} cm/s ({best_fitness:.4f} m; what enjoy replays)"
    else:
        result = (
            f"deterministic policy (what enjoy replays) {speed:.3f} cm/s, "
            f"best sampled episode {sampled:.3f} cm/s"
        )
    files = ", ".join(sorted(p.name + "/" * p.is_dir() for p in run.iterdir()))
    print(
        f"{config.algo}+{config.policy} on {run_name(config)}: {result} after "
        f"{fitness_log.count} evaluations, {elapsed:.0f} s; wrote {run}/: {files}"
    )
    return run


def record_best(model: Any, config: TrainConfig, run: Path, best: np.ndarray) -> Path:
    model.policy.load_from_vector(best)
    env = make_env(config, render_mode="rgb_array")
    _, frames = replay(model, env, render=True)
    env.close()
    path = write_video(frames, run / "best_gait.gif", fps=5)
    tb = next((f.writer for f in model.logger.output_formats if hasattr(f, "writer")), None)
    if tb is not None:
        tensorboard_video(tb, "video/best_gait", frames, fps=5, step=model.num_timesteps)
    return path


@command
def main(argv: list[str] | None = None) -> Path:
    parser = build_parser()
    args = from_args(TrainArgs, parser.parse_args(argv), parser)
    try:
        config = args.config()
    except FieldError as error:
        raise parser.fail(error) from None
    # The networks are small: one torch thread runs PPO's update many times faster than
    # one per core, whose threads also fight MuJoCo's batch for the cores
    # (python -m benchmarks.ppo_speed --torch-threads 0 against the default 1).
    import torch

    torch.set_num_threads(1)
    try:
        return train(config, args.log_dir, video=args.video, verbose=args.verbose)
    except FieldError as error:  # the algorithm's own refusal of a hyperparameter
        raise parser.fail(error) from None


if __name__ == "__main__":
    main()
