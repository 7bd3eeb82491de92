"""Train one of the paper's frameworks on one robot, with a run folder and TensorBoard.

    python -m baselines.train --algo revde --policy cpg              # CPG + RevDE, spider
    python -m baselines.train --algo revde --policy ann --robot gecko
    python -m baselines.train --algo ppo --robot snake --video       # DRL + PPO
    python -m baselines.train --algo cmaes --policy cpg --body "C[F:H0-B0,Bk:H0-B0]"
    python -m baselines.train --algo revde --policy cpg -params population_size:20 f:0.7

The budget is ``--evaluations`` 30 s episodes (the paper's 1000), converted to timesteps
(150 per evaluation): RevDE runs 34 generations, PPO 100 updates of 10 episodes. Each
run writes ``<log-dir>/<algo>_<policy>/<Robot>_<N>/``:

=====================  =====================================================
file                   what it holds
=====================  =====================================================
``config.json``        the command line and every resolved hyperparameter
``model.zip``          the final model, loadable by the algorithm's ``load``
``best_params.npy``    the best parameter vector found
``evaluations.csv``    every evaluation: index, timestep, fitness (m, cm/s)
``progress.csv``       the SB3 logger's table, one row per generation/update
``events.out.*``       TensorBoard: ``fitness/*``, ``fitness_by_evaluation/*``,
                       ``train/*`` (PPO), the HParams tab, the best gait (--video)
=====================  =====================================================

``python -m baselines.enjoy --run <folder>`` replays the best controller.
"""

from __future__ import annotations

import argparse
import ast
import hashlib
import json
import math
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.logger import HParam, configure
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

import modbot_gym
import zoo
from baselines.black_box import BlackBoxAlgorithm
from baselines.callbacks import FitnessLogger
from baselines.cmaes import CMAES
from baselines.ppo import PAPER_N_ENVS, PaperPPO, make_paper_ppo, make_vec_env_for
from baselines.revde import RevDE
from baselines.video import replay, tensorboard_video, write_video
from modbot_gym.body import Body, BodySpecError
from modbot_gym.cli import ArgumentError, Parser
from modbot_gym.model import PHYSICS_PRESETS, resolve_physics

ALGORITHMS: dict[str, type] = {"revde": RevDE, "cmaes": CMAES, "ppo": PaperPPO}
POLICIES = {"cpg": "CpgPolicy", "ann": "AnnPolicy", "mlp": "MlpPolicy", "drl": "DrlPolicy"}
#: The policies each algorithm can train, the first its default.
VALID_POLICIES = {"revde": ("cpg", "ann", "mlp"), "cmaes": ("cpg", "ann", "mlp"), "ppo": ("drl",)}
EPISODE_STEPS = modbot_gym.MAX_EPISODE_STEPS
#: PPO's ``-params vec_env:...``: its environments in this process or one process each.
VEC_ENVS = {"dummy": DummyVecEnv, "subproc": SubprocVecEnv}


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
        if key not in PARAM_CHECKS:
            continue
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


def parse_params(items: list[str]) -> dict[str, Any]:
    """``key:value`` pairs; values are Python literals where they parse as one."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition(":")
        if not sep or not key:
            raise ArgumentError(f"-params wants key:value, got {item!r}")
        try:
            out[key] = ast.literal_eval(raw)
        except (ValueError, SyntaxError):
            out[key] = raw
    return out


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
    p.add_argument("--physics", default="paper", help=f"one of {', '.join(PHYSICS_PRESETS)}")
    p.add_argument("--timestep", type=float, help="override the preset's time step, s")
    p.add_argument("--integrator", help="override the preset's integrator (euler, rk4, ...)")
    p.add_argument("--log-dir", default="logs")
    p.add_argument(
        "--max-episode-steps",
        type=int,
        default=EPISODE_STEPS,
        help="control steps per evaluation (default 150 = 30 s; shorter only for smoke tests)",
    )
    p.add_argument("-params", nargs="+", default=[], metavar="KEY:VALUE", help="hyperparameters")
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
            specs = zoo.load_suite(args.suite) if args.suite else modbot_gym.SUITE_SPECS
        except (FileNotFoundError, ValueError) as exc:  # BodySpecError is a ValueError
            raise ArgumentError(f"--suite: {exc}") from None
        default = "spider" if not args.suite else next(iter(specs))
        robot = args.robot if args.robot is not None else default
        if robot not in specs:
            raise ArgumentError(f"unknown robot {robot!r}; choose one of {', '.join(specs)}")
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
    )


def run_name(config: TrainConfig) -> str:
    if config.robot is not None:
        return config.robot.capitalize()
    return "Body" + hashlib.sha1(config.body.encode()).hexdigest()[:8]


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
    params = dict(config.params)
    try:
        if config.algo == "ppo":
            n_envs = int(params.pop("n_envs", PAPER_N_ENVS))
            vec_env = params.pop("vec_env", None)
            if vec_env is not None and vec_env not in VEC_ENVS:
                raise ArgumentError(
                    f"-params vec_env:{vec_env}; choose one of {', '.join(VEC_ENVS)}"
                )
            # One episode per environment per update, two minibatches per epoch: the
            # paper's 150 and 750 at full-length episodes and 10 environments.
            params.setdefault("n_steps", config.max_episode_steps)
            params.setdefault("batch_size", n_envs * params["n_steps"] // 2)
            env = make_vec_env_for(
                Body.parse(config.body),
                n_envs=n_envs,
                seed=config.seed,
                vec_env_cls=VEC_ENVS.get(vec_env),
                env_kwargs={**config.env_kwargs, "max_episode_steps": config.max_episode_steps},
            )
            return make_paper_ppo(env, seed=config.seed, **params)
        algo = ALGORITHMS[config.algo]
        return algo(POLICIES[config.policy], make_env(config), seed=config.seed, **params)
    except (TypeError, ValueError, AssertionError) as exc:  # e.g. an unknown name
        message = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ArgumentError(f"-params: {message}") from None


def hyperparameters(model: Any) -> dict[str, Any]:
    """The model's scalar hyperparameters, for config.json and TensorBoard's HParams."""
    names = [
        "population_size", "f", "cr", "popsize", "sigma0", "n_eval_episodes",
        "n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda", "ent_coef", "vf_coef",
        "max_grad_norm", "n_envs",
    ]  # fmt: skip
    out = {k: getattr(model, k) for k in names if hasattr(model, k)}
    if hasattr(model, "clip_range"):
        out["clip_range"] = float(model.clip_range(1.0))
    if hasattr(model, "lr_schedule") and not isinstance(model, BlackBoxAlgorithm):
        out["learning_rate"] = float(model.lr_schedule(1.0))
        for group in model.policy.optimizer.param_groups:
            if "name" in group:
                out[f"learning_rate_{group['name']}"] = float(model.lr_schedule(1.0)) * group.get(
                    "lr_scale", 1.0
                )
    if isinstance(model, BlackBoxAlgorithm) and hasattr(model.optimiser, "popsize"):
        out["popsize"] = int(model.optimiser.popsize)
    if hasattr(model, "policy"):
        out["num_params"] = int(sum(p.numel() for p in model.policy.parameters()))
    return {
        k: (v if isinstance(v, bool | int | float | str) or v is None else str(v))
        for k, v in out.items()
    }


def train(
    config: TrainConfig, log_dir: str | Path = "logs", *, video: bool = False, verbose: int = 0
) -> Path:
    """Run one training as configured; returns the run folder."""
    model = build_model(config)
    try:
        run = new_run_dir(log_dir, config)
    except OSError as exc:
        raise ArgumentError(f"--log-dir {log_dir}: {exc.strerror or exc}") from None
    model.set_logger(configure(str(run), ["csv", "tensorboard"] + (["stdout"] if verbose else [])))
    hparams = hyperparameters(model)
    (run / "config.json").write_text(
        json.dumps(
            {"config": asdict(config), "hyperparameters": hparams, "argv": sys.argv}, indent=2
        )
    )
    episode_seconds = config.max_episode_steps * model.get_env().get_attr("control_period")[0]
    fitness_log = FitnessLogger(run / "evaluations.csv", episode_seconds=episode_seconds)
    model.logger.record(
        "hparams",
        HParam(
            {**hparams, "algo": config.algo, "policy": config.policy, "seed": config.seed},
            {"fitness/best_so_far": 0.0},
        ),
        exclude=("stdout", "log", "json", "csv"),
    )
    start = time.perf_counter()
    model.learn(config.total_timesteps, callback=fitness_log, progress_bar=True)
    model.save(run / "model.zip")
    if isinstance(model, BlackBoxAlgorithm):
        best = model.best_params
    else:
        best = fitness_log.best_parameters
    np.save(run / "best_params.npy", best)
    best_fitness = fitness_log.best_so_far
    if video:
        record_best(model, config, run, best)
    elapsed = time.perf_counter() - start
    print(
        f"{config.algo}+{config.policy} on {run_name(config)}: best speed "
        f"{fitness_log.speed(best_fitness):.3f} cm/s ({best_fitness:.4f} m) after "
        f"{fitness_log.count} evaluations, {elapsed:.0f} s; run folder {run}"
    )
    return run


def load_best(model: Any, best: np.ndarray) -> None:
    """Put the best parameters into the model's policy (black-box or PPO)."""
    if isinstance(model, BlackBoxAlgorithm):
        model.policy.set_vector(best)
    else:
        model.policy.load_from_vector(best)


def record_best(model: Any, config: TrainConfig, run: Path, best: np.ndarray) -> Path:
    load_best(model, best)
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
    return train(config, args.log_dir, video=args.video, verbose=args.verbose)


if __name__ == "__main__":
    main()
