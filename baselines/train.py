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
time; Ctrl-C saves the best so far and marks ``config.json`` incomplete. Each run writes
``<log-dir>/<algo>_<policy>/<Name>_<N>/`` (the robot's name, ``Body-<hash>`` for a
custom body, or ``--name``):

=====================  =====================================================
file                   what it holds
=====================  =====================================================
``config.json``        the command line, every resolved hyperparameter and
                       environment argument, and what ran (``ran``)
``model.zip``          the final model, loadable by the algorithm's ``load``
``best_params.npy``    the best parameter vector found
``evaluations.csv``    every evaluation: index, timestep, fitness (m, cm/s)
``progress.csv``       the SB3 logger's table, one row per generation/update
``events.out.*``       TensorBoard: ``fitness/*``, ``fitness_by_evaluation/*``,
                       ``train/*`` (PPO), the HParams tab, the best gait (--video)
``best_gait.gif``      with ``--video``: the best controller's episode
=====================  =====================================================

``python -m baselines.enjoy --run <folder>`` replays the best controller.
"""

from __future__ import annotations

import argparse
import ast
import difflib
import hashlib
import json
import math
import os
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.callbacks import CallbackList, ProgressBarCallback
from stable_baselines3.common.logger import HParam, configure
from stable_baselines3.common.utils import LinearSchedule
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

import modbot_gym
from baselines.black_box import BlackBoxAlgorithm
from baselines.callbacks import FitnessLogger
from baselines.frameworks import ALGORITHMS, POLICIES, VALID_POLICIES
from baselines.ppo import PAPER_N_ENVS, make_paper_ppo, make_vec_env_for
from baselines.vec_env import ModBotVecEnv
from baselines.video import replay, tensorboard_video, write_video
from modbot_gym.body import Body, BodySpecError
from modbot_gym.cli import ArgumentError, Parser
from modbot_gym.env import ModBotEnv
from modbot_gym.model import DEFAULT_PHYSICS, PHYSICS_PRESETS, resolve_physics

#: PPO's ``-params vec_env:...``: its environments in one MuJoCo batch (the default; with
#: ``nthread:K`` MuJoCo threads, 0 = every core), one after another in this process, or
#: one process each.
VEC_ENVS = {"batched": ModBotVecEnv, "dummy": DummyVecEnv, "subproc": SubprocVecEnv}


@dataclass(frozen=True)
class TrainConfig:
    """Everything a run is made from; saved as ``config.json`` in the run folder."""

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


#: The scalar hyperparameters checked on the command line: (types, lowest, highest,
#: lowest excluded). Others go to the algorithm as they are, which names what it refuses.
PARAM_CHECKS: dict[str, tuple[tuple[type, ...], float, float, bool]] = {
    "population_size": ((int,), 3, math.inf, False),
    "f": ((int, float), -math.inf, math.inf, False),
    "cr": ((int, float), 0.0, 1.0, False),
    "popsize": ((int,), 2, math.inf, False),
    "sigma0": ((int, float), 0.0, math.inf, True),
    "n_eval_episodes": ((int,), 1, math.inf, False),
    "nthread": ((int,), 0, math.inf, False),
    "batched": ((bool,), 0, 1, False),
    "n_envs": ((int,), 1, math.inf, False),
    "n_steps": ((int,), 1, math.inf, False),
    "batch_size": ((int,), 2, math.inf, False),
    "n_epochs": ((int,), 1, math.inf, False),
    "gamma": ((int, float), 0.0, 1.0, False),
    "gae_lambda": ((int, float), 0.0, 1.0, False),
    "clip_range": ((int, float), 0.0, math.inf, True),
    "ent_coef": ((int, float), 0.0, math.inf, False),
    "vf_coef": ((int, float), 0.0, math.inf, False),
    "max_grad_norm": ((int, float), 0.0, math.inf, True),
    "learning_rate": ((int, float), 0.0, math.inf, True),
}


#: The hyperparameters that are dicts of keyword arguments.
DICT_PARAMS = ("policy_kwargs", "cma_options")


def check_params(params: dict[str, Any]) -> None:
    """Refuse a known hyperparameter of the wrong type or out of range, in one line."""
    for key, value in params.items():
        if key in DICT_PARAMS and not isinstance(value, dict):
            raise ArgumentError(f"-params {key}:{value!r} must be a dict, e.g. {key}:{{}}")
        pair = isinstance(value, tuple | list) and len(value) == 2
        if key == "bounds" and value is not None and not pair:
            raise ArgumentError(f"-params bounds:{value!r} must be (low, high) or None")
        if key not in PARAM_CHECKS or (key in SCHEDULE_KEYS and isinstance(value, str)):
            continue  # unknown here, or a schedule (lin_<x>), which resolve_schedules reads
        types, low, high, open_low = PARAM_CHECKS[key]
        is_bool = isinstance(value, bool)
        if (is_bool and bool not in types) or not isinstance(value, types):
            names = " or ".join(t.__name__ for t in types)
            raise ArgumentError(f"-params {key}:{value!r} must be a {names}")
        if not is_bool and not (low <= value <= high and not (open_low and value == low)):
            bound = f"{'>' if open_low else '>='} {low}" + (
                f" and <= {high}" if high < math.inf else ""
            )
            raise ArgumentError(f"-params {key}:{value!r} must be {bound}")


def parse_params(items: list[str], flag: str = "-params") -> dict[str, Any]:
    """``key:value`` pairs (RL Zoo's ``StoreDict``), values by :func:`parse_value`."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition(":")
        if not sep or not key:
            raise ArgumentError(f"{flag} wants key:value, got {item!r}")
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
                raise ArgumentError(f"-params {key}:{value}: a schedule is lin_<initial value>")
            out[key] = LinearSchedule(start, 0.0, 1.0)
    return out


def find_robot(name: str, names: Any) -> str:
    """The robot of ``names`` that ``name`` means, case-insensitively; else exit 2."""
    lookup = {n.lower(): n for n in names}
    if name.lower() in lookup:
        return lookup[name.lower()]
    close = difflib.get_close_matches(name.lower(), lookup, n=1)
    hint = f"did you mean {lookup[close[0]]!r}? " if close else ""
    raise ArgumentError(f"unknown robot {name!r}; {hint}choose one of {', '.join(names)}")


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="python -m baselines.train", description=__doc__.splitlines()[0])
    p.add_argument("--algo", required=True, choices=list(ALGORITHMS))
    p.add_argument("--policy", choices=list(POLICIES), help="default: cpg, or drl for ppo")
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--robot", help=f"a suite robot (default spider): {', '.join(modbot_gym.SUITE)}"
    )
    where.add_argument("--body", help="a body in the one-line notation instead of a suite robot")
    p.add_argument(
        "--suite", help="a folder of body specs (zoo.generate's output): --robot names one of them"
    )
    p.add_argument("--evaluations", type=int, default=1000, help="30 s episodes (default 1000)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--physics", default=DEFAULT_PHYSICS, help=f"one of {', '.join(PHYSICS_PRESETS)}"
    )
    p.add_argument("--timestep", type=float, help="override the preset's time step, s")
    p.add_argument("--integrator", help="override the preset's integrator (euler, rk4, ...)")
    p.add_argument("--log-dir", default="logs")
    p.add_argument(
        "--max-episode-steps",
        type=int,
        default=modbot_gym.MAX_EPISODE_STEPS,
        help="control steps per evaluation (default 150 = 30 s; shorter only for smoke tests)",
    )
    p.add_argument(
        "-params",
        nargs="+",
        default=[],
        metavar="KEY:VALUE",
        help="hyperparameters, RL Zoo's syntax: f:0.7 policy_kwargs:dict(width=32) "
        "learning_rate:lin_3e-4",
    )
    p.add_argument(
        "--env-kwargs",
        nargs="+",
        default=[],
        metavar="KEY:VALUE",
        help="arguments of the environment, e.g. torque_limit:0.948 self_collision:False",
    )
    p.add_argument("--name", help="the run folder's name (default: the robot's, or Body-<hash>)")
    p.add_argument("--video", action="store_true", help="record the best gait at the end")
    p.add_argument("--verbose", type=int, default=0, help="1: print the SB3 table each generation")
    return p


def resolve(args: argparse.Namespace) -> TrainConfig:
    """Check the command line as a whole and turn it into a :class:`TrainConfig`."""
    valid = VALID_POLICIES[args.algo]
    policy = args.policy or valid[0]
    if policy not in valid:
        raise ArgumentError(
            f"--algo {args.algo} cannot train --policy {policy}; choose one of {', '.join(valid)}"
        )
    if args.body is not None:
        try:
            body = str(Body.parse(args.body))
        except BodySpecError as exc:
            raise ArgumentError(f"--body: {exc}") from None
        robot = None
    else:
        try:
            specs = modbot_gym.load_suite(args.suite) if args.suite else modbot_gym.SUITE_SPECS
        except (FileNotFoundError, ValueError) as exc:  # BodySpecError is a ValueError
            raise ArgumentError(f"--suite: {exc}") from None
        default = "spider" if not args.suite else next(iter(specs))
        robot = find_robot(args.robot if args.robot is not None else default, specs)
        try:
            body = str(Body.parse(specs[robot]))
        except BodySpecError as exc:
            raise ArgumentError(f"--suite {args.suite}, {robot}.txt: {exc}") from None
    if args.physics not in PHYSICS_PRESETS:
        raise ArgumentError(
            f"unknown --physics {args.physics!r}; choose one of {', '.join(PHYSICS_PRESETS)}"
        )
    env_kwargs: dict[str, Any] = {"physics": args.physics}
    for flag in ("timestep", "integrator"):
        if getattr(args, flag) is not None:
            env_kwargs[flag] = getattr(args, flag)
    try:
        resolve_physics(**env_kwargs)
    except ValueError as exc:
        raise ArgumentError(str(exc)) from None
    extra = parse_params(args.env_kwargs, "--env-kwargs")
    flags = {"physics": "--physics", "timestep": "--timestep", "integrator": "--integrator"}
    flags |= {"max_episode_steps": "--max-episode-steps", "body": "--body or --robot"}
    flags |= {"render_mode": "enjoy --video"}
    for key in sorted(extra.keys() & flags.keys()):
        raise ArgumentError(f"--env-kwargs {key}: set it with {flags[key]}")
    env_kwargs.update(extra)
    try:  # a bad name or value is refused now, in one line, not at the first reset
        ModBotEnv(body, **env_kwargs).close()
    except (TypeError, ValueError) as exc:
        raise ArgumentError(f"--env-kwargs: {exc}") from None
    if Body.parse(body).num_hinges == 0:
        raise ArgumentError(f"the body {body} has no hinge: there is nothing to control")
    if args.evaluations < 1:
        raise ArgumentError(f"--evaluations must be >= 1, got {args.evaluations}")
    if not 0 <= args.seed < 2**32:
        raise ArgumentError(f"--seed must be in [0, 2**32), got {args.seed}")
    if args.max_episode_steps < 1:
        raise ArgumentError(f"--max-episode-steps must be >= 1, got {args.max_episode_steps}")
    params = parse_params(args.params)
    check_params(params)
    if args.algo == "ppo":
        check_ppo_budget(args.evaluations, args.max_episode_steps, params)
    if args.name is not None and (not args.name or "/" in args.name or args.name.startswith(".")):
        raise ArgumentError(f"--name {args.name!r} must be a plain folder name")
    return TrainConfig(
        algo=args.algo,
        policy=policy,
        robot=robot,
        body=body,
        evaluations=args.evaluations,
        seed=args.seed,
        physics=args.physics,
        max_episode_steps=args.max_episode_steps,
        total_timesteps=args.evaluations * args.max_episode_steps,
        params=params,
        env_kwargs=env_kwargs,
        name=args.name,
    )


def check_ppo_budget(evaluations: int, episode_steps: int, params: dict[str, Any]) -> None:
    """Exit 2 unless PPO can run exactly ``evaluations`` episodes in whole updates.

    An update collects ``n_envs x n_steps`` steps, which is ``n_envs x n_steps /
    episode_steps`` whole episodes only if ``n_steps`` is a multiple of the episode.
    """
    n_envs = int(params.get("n_envs", PAPER_N_ENVS))
    n_steps = int(params.get("n_steps", episode_steps))
    if n_steps % episode_steps:
        raise ArgumentError(
            f"-params n_steps:{n_steps} is not a whole number of {episode_steps}-step episodes"
        )
    per_update = n_envs * n_steps // episode_steps
    if evaluations % per_update:
        lower = evaluations // per_update * per_update
        choices = " or ".join(str(n) for n in (lower, lower + per_update) if n > 0)
        raise ArgumentError(
            f"--evaluations {evaluations}: PPO runs {per_update} episodes per update "
            f"({n_envs} environments x {n_steps // episode_steps}), so give a multiple of "
            f"{per_update}: {choices}"
        )


def run_name(config: TrainConfig) -> str:
    """``--name``, else the robot's name (``Spider``), else ``Body-<8 hex of the spec>``."""
    if config.name is not None:
        return config.name
    if config.robot is not None:
        return config.robot.capitalize()
    return "Body-" + hashlib.sha1(config.body.encode()).hexdigest()[:8]


def new_run_dir(log_dir: str | Path, config: TrainConfig) -> Path:
    """``<log_dir>/<algo>_<policy>/<Robot>_<N>``, N one more than any run there already."""
    parent = Path(log_dir) / f"{config.algo}_{config.policy}"
    parent.mkdir(parents=True, exist_ok=True)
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


def build_model(config: TrainConfig):
    """The algorithm of a config, on a fresh environment.

    Raises:
        ArgumentError: the environment cannot be made as configured (a time step that
            does not divide the control period), or the algorithm refuses a
            hyperparameter; one line.
    """
    try:
        make_env(config).close()  # here, not in a worker process: the error reads clearly
    except (TypeError, ValueError) as exc:
        raise ArgumentError(f"the environment: {exc}") from None
    params = resolve_schedules(config.params)
    try:
        if config.algo == "ppo":
            n_envs = int(params.pop("n_envs", PAPER_N_ENVS))
            vec_env = params.pop("vec_env", "batched")
            if vec_env not in VEC_ENVS:
                raise ArgumentError(
                    f"-params vec_env:{vec_env}; choose one of {', '.join(VEC_ENVS)}"
                )
            nthread = params.pop("nthread", 0)
            if nthread != 0 and vec_env != "batched":
                raise ArgumentError(f"-params nthread: only with vec_env:batched, not {vec_env}")
            # One episode per environment per update, two minibatches per epoch: the
            # paper's 150 and 750 at full-length episodes and 10 environments.
            params.setdefault("n_steps", config.max_episode_steps)
            params.setdefault("batch_size", n_envs * params["n_steps"] // 2)
            env = make_vec_env_for(
                Body.parse(config.body),
                n_envs=n_envs,
                seed=config.seed,
                vec_env_cls=VEC_ENVS[vec_env],
                env_kwargs={**config.env_kwargs, "max_episode_steps": config.max_episode_steps},
                nthread=nthread,
            )
            return make_paper_ppo(env, seed=config.seed, **params)
        algo = ALGORITHMS[config.algo]
        return algo(POLICIES[config.policy], make_env(config), seed=config.seed, **params)
    except (TypeError, ValueError, AssertionError) as exc:  # e.g. an unknown name
        message = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ArgumentError(f"-params: {message}") from None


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


def write_config(run: Path, config: TrainConfig, hparams: dict[str, Any], ran: dict) -> None:
    """``config.json``: the command line, the config, the hyperparameters and what ran."""
    (run / "config.json").write_text(
        json.dumps(
            {"config": asdict(config), "hyperparameters": hparams, "argv": sys.argv, "ran": ran},
            indent=2,
        )
    )


def train(
    config: TrainConfig, log_dir: str | Path = "logs", *, video: bool = False, verbose: int = 0
) -> Path:
    """Run one training as configured; returns the run folder.

    Ctrl-C ends the run cleanly: the best parameters so far and the model are saved,
    ``config.json`` says ``"complete": false``, and :class:`Interrupted` (exit status
    130 from the command line) is raised after one line.
    """
    model = build_model(config)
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
    fitness_log = FitnessLogger(
        run / "evaluations.csv", episode_seconds, max_evaluations=config.evaluations
    )
    model.logger.record(
        "hparams",
        HParam(
            {**hparams, "algo": config.algo, "policy": config.policy, "seed": config.seed},
            {"fitness/best_so_far": 0.0},
        ),
        exclude=("stdout", "log", "json", "csv"),
    )
    callbacks = CallbackList([fitness_log, ProgressBarCallback()])
    start = time.perf_counter()
    interrupted = False
    try:
        model.learn(config.total_timesteps, callback=callbacks)
    except KeyboardInterrupt:
        interrupted = True
        callbacks.on_training_end()  # closes evaluations.csv and the progress bar
    model.save(run / "model.zip")
    best, best_fitness = fitness_log.best_parameters, fitness_log.best_so_far
    ran: dict[str, Any] = {
        "complete": not interrupted,
        "status": "interrupted" if interrupted else "complete",
        "evaluations": fitness_log.count,
        "timesteps": int(model.num_timesteps),
        "seconds": round(time.perf_counter() - start, 1),
    }
    if best is None:  # interrupted before the first evaluation finished
        write_config(run, config, hparams, ran)
        raise Interrupted(f"interrupted before any evaluation finished; {run} holds model.zip")
    np.save(run / "best_params.npy", best)
    sampled = fitness_log.speed(best_fitness)
    ran["best_speed_cm_s"] = sampled
    if interrupted:
        write_config(run, config, hparams, ran)
        raise Interrupted(
            f"interrupted after {fitness_log.count} of {config.evaluations} evaluations: "
            f"best so far {sampled:.3f} cm/s saved in {run} (config.json marks it incomplete)"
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
    files = ", ".join(sorted(p.name for p in run.iterdir()))
    print(
        f"{config.algo}+{config.policy} on {run_name(config)}: {result} after "
        f"{fitness_log.count} evaluations, {elapsed:.0f} s; wrote {run}/: {files}"
    )
    return run


class Interrupted(SystemExit):
    """Ctrl-C during training: one line on stderr, exit status 130, the run folder kept."""

    def __init__(self, message: str):
        print(f"train: {message}", file=sys.stderr)
        super().__init__(130)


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


def main(argv: list[str] | None = None) -> Path:
    args = build_parser().parse_args(argv)
    config = resolve(args)
    # The networks are small: one torch thread runs PPO's update many times faster than
    # one per core, whose threads also fight MuJoCo's batch for the cores
    # (python -m benchmarks.ppo_speed --torch-threads 0 against the default 1).
    torch.set_num_threads(1)
    return train(config, args.log_dir, video=args.video, verbose=args.verbose)


if __name__ == "__main__":
    main()
