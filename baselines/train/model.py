"""The model of a run and its environments, built from a checked configuration.

:func:`build_model` builds the algorithm on the run's environment (PPO: its vector of
environments), :func:`checked_model` turns the algorithm's own refusal of a
hyperparameter into one line, :func:`policy_model` builds one only to replay a learned
vector. The rest measure a run: its estimated wall time, its hyperparameters, the
deterministic speed of what it learned, and the video of its best gait.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from baselines.frameworks import POLICIES, algorithm
from baselines.train.config import TrainConfig
from baselines.train.params import PPO_ENV_PARAMS, resolve_schedules
from baselines.video import replay, tensorboard_video, write_video
from modbot_gym.cli import FieldError


def make_env(config: TrainConfig, render_mode: str | None = None) -> gym.Env:
    """The run's environment, by ``gym.make`` (time-limited to its episode)."""
    return gym.make(
        "ModBot-v0",
        body=config.body,
        max_episode_steps=config.max_episode_steps,
        render_mode=render_mode,
        **config.env_arguments(),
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
        config.body,
        n_envs=n_envs,
        seed=config.seed,
        vec_env_cls=vec_envs[vec_env],
        env_kwargs={**config.env_arguments(), "max_episode_steps": config.max_episode_steps},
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


def record_best(model: Any, config: TrainConfig, run: Path, best: np.ndarray) -> Path:
    """``best_gait.gif`` in the run folder, and on TensorBoard: an episode of ``best``."""
    model.policy.load_from_vector(best)
    env = make_env(config, render_mode="rgb_array")
    _, frames = replay(model, env, render=True)
    env.close()
    path = write_video(frames, run / "best_gait.gif", fps=5)
    tb = next((f.writer for f in model.logger.output_formats if hasattr(f, "writer")), None)
    if tb is not None:
        tensorboard_video(tb, "video/best_gait", frames, fps=5, step=model.num_timesteps)
    return path
