"""Replay the best controller of a training run for one episode.

    python -m baselines.enjoy --run logs/revde_cpg/Spider_1
    python -m baselines.enjoy --run logs/ppo_drl/Snake_2 --video    # <run>/gait.gif
    python -m baselines.enjoy --run logs/ppo_drl/Snake_2 --video gait.mp4
    python -m baselines.enjoy --run logs/revde_ann/Spider_1 --draws 20
    python -m baselines.enjoy --run logs/revde/ModBot-Gecko-v0_1   # an RL Zoo run

Loads the run's model and its best parameters, runs one deterministic episode on the
run's body and physics, and prints the speed in cm/s. For the deterministic controllers
(CPG and ANN) that is the best fitness logged during training; for PPO it is the mean
action of the policy that produced the best episode, which sampled its actions.

A learned gait is often chaotic, and the best of many episodes a lucky one. ``--draws N``
also scores the controller as :func:`baselines.evaluate` does: N episodes at once in one
batch (MuJoCo's batched stepping), each with every hinge started uniformly within
±0.01 rad (:data:`~baselines.scoring.NOISE_RAD`, seeded), and prints each draw's speed,
their mean and its 95% interval: what the controller walks at when it is not started
exactly where it learned (``baselines.study replay`` scores a study's runs so).

A run folder of RL Zoo (``python -m baselines.rl_zoo --algo revde|cmaes``, module
:mod:`baselines.rl_zoo`) is replayed from its final model (``<env>.zip``, whose policy
holds the best parameters found) on the environment and ``env_kwargs`` of its
``<env>/args.yml``; RL Zoo's PPO writes pickles, which ``python -m rl_zoo3.enjoy`` loads.

Nothing in the run folder is unpickled, so a run folder from anyone is safe to replay:
a file that is not what it should be ends the command with one line naming it (exit
status 2). Only regular files are opened (a FIFO would block), each size-capped before
it is read, JSON at most 32 deep (:mod:`modbot_gym.files`), and every value of
``config.json`` is bounded before use (``max_episode_steps`` at most
:data:`~baselines.train.LONGEST_EPISODE`): a doctored folder fails within a second.
"""

from __future__ import annotations

import io
import pickle
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

from baselines.archive import read_member
from baselines.frameworks import algorithm
from baselines.scoring import MAX_DRAWS, NOISE_RAD, Score, evaluate
from baselines.train import TrainConfig, make_env, policy_model
from baselines.video import VIDEO_SUFFIXES, replay, write_video
from modbot_gym.cli import ArgumentError, FieldError, Parser, command, output_path
from modbot_gym.files import open_regular, read_file, read_json

#: What ``ran`` of a run's ``config.json`` may say of its ``status``.
STATUSES = ("running", "complete", "interrupted")
#: The most an RL Zoo run's args.yml is read of (a few kB in practice).
MAX_ARGS_BYTES = 1 << 20
#: The largest ``best_params.npy`` read: the ANN of the largest body has about 3000
#: parameters, 24 KB.
MAX_PARAMS_BYTES = 16 << 20


def read_config(run: Path) -> TrainConfig:
    """The run's ``config.json`` as a :class:`TrainConfig` (:func:`read_run_config`)."""
    return read_run_config(run)[0]


def read_run_config(run: Path) -> tuple[TrainConfig, dict[str, Any]]:
    """The run's ``config.json`` as a :class:`TrainConfig` (:meth:`TrainConfig.from_dict
    <baselines.train.TrainConfig.from_dict>`, which checks, and bounds, every field, and
    builds no model) and what ran (``ran``, checked), or one line naming the file.

    The file is read as every file of a run folder is (:mod:`modbot_gym.files`): a
    regular file only, at most 1 MiB, nested at most 32 deep.
    """
    path = run / "config.json"
    try:
        written = read_json(path)
    except (OSError, ValueError) as exc:
        raise ArgumentError(f"{path} is not readable JSON ({exc})") from None
    if not isinstance(written, dict) or not isinstance(written.get("config"), dict):
        raise ArgumentError(f"{path} is not a run's config (no JSON object 'config' in it)")
    try:
        config = TrainConfig.from_dict(written["config"])
    except TypeError as exc:  # a field missing, or one TrainConfig does not have
        raise ArgumentError(f"{path} is not a run's config ({exc})") from None
    except FieldError as exc:
        raise ArgumentError(f"{path}: {exc}") from None
    return config, read_ran(path, written.get("ran", {}))


def read_ran(path: Path, ran: Any) -> dict[str, Any]:
    """``ran`` of a config.json: an object whose ``status`` is one of :data:`STATUSES`
    and whose ``evaluations`` is a count; or one line naming the file."""
    if not isinstance(ran, dict):
        raise ArgumentError(f"{path}: 'ran' must be a JSON object, got {ran!r:.40}")
    status, count = ran.get("status", "complete"), ran.get("evaluations", 0)
    if status not in STATUSES:
        raise ArgumentError(f"{path}: 'ran' status {status!r:.40} is not one of {STATUSES}")
    if isinstance(count, bool) or not isinstance(count, int) or count < 0:
        raise ArgumentError(f"{path}: 'ran' evaluations {count!r:.40} is no count")
    return ran


def load_model(config: TrainConfig, run: Path, env):
    """The run's final model, loaded without unpickling anything from the run folder.

    A black-box model file holds only arrays and JSON (:mod:`baselines.archive`). For PPO
    a fresh model is built from ``config.json`` and only the policy's weights are read
    from ``model.zip``, by ``torch.load(weights_only=True)``; SB3's ``PPO.load`` would
    unpickle the rest of the file, which can run any code.
    """
    path = run / "model.zip"
    if config.algo != "ppo":
        try:  # with the run's env: a model of other spaces than its body's is refused
            return algorithm(config.algo).load(path, env=env, device="cpu")
        except ValueError as exc:
            raise ArgumentError(str(exc)) from None
    import torch

    try:
        model = policy_model(config)
    except FieldError as exc:
        raise ArgumentError(f"{run / 'config.json'}: {exc}") from None
    try:
        weights = torch.load(io.BytesIO(read_member(path, "policy.pth")), weights_only=True)
        model.policy.load_state_dict(weights)
    except (ValueError, RuntimeError, pickle.UnpicklingError, EOFError, TypeError) as exc:
        message = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ArgumentError(f"{path}: its policy weights do not load ({message})") from None
    return model


def read_best(config: TrainConfig, model, run: Path) -> np.ndarray:
    """``best_params.npy``: a finite float vector of the policy's size, never unpickled."""
    path = run / "best_params.npy"
    try:
        with open_regular(path, MAX_PARAMS_BYTES) as file:
            best = np.load(file, allow_pickle=False)
    except (OSError, ValueError, EOFError) as exc:
        raise ArgumentError(f"{path} is not a readable array ({exc})") from None
    size = sum(p.numel() for p in model.policy.parameters())
    if best.dtype.kind not in "fiu" or best.shape != (size,):
        raise ArgumentError(
            f"{path} holds a {best.dtype} array of shape {best.shape}, "
            f"not the policy's {size} parameters"
        )
    if not np.isfinite(best).all():
        raise ArgumentError(f"{path} has non-finite values (NaN or inf): not a trained policy")
    return best


class _RlZooLoader(yaml.SafeLoader):
    """YAML's safe loader, and the one tag RL Zoo writes (its ``OrderedDict``) as a dict."""


def _ordered_dict(loader: yaml.SafeLoader, node: yaml.Node) -> dict:
    (pairs,) = loader.construct_sequence(node, deep=True)
    return dict(pairs)


_RlZooLoader.add_constructor(
    "tag:yaml.org,2002:python/object/apply:collections.OrderedDict", _ordered_dict
)


def read_rl_zoo_args(run: Path) -> tuple[str, dict] | None:
    """The ``<env>`` folder and the arguments of an RL Zoo run folder (its
    ``<env>/args.yml``, read without constructing any object), or None where it has none."""
    found = sorted(run.glob("*/args.yml"))
    if not found:
        return None
    try:
        text = read_file(found[0], MAX_ARGS_BYTES).decode()
        args = yaml.load(text, Loader=_RlZooLoader)  # safe: no tag but the one
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        message = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ArgumentError(f"{found[0]} is not RL Zoo's plain YAML ({message})") from None
    if not isinstance(args, dict) or not {"algo", "env"} <= args.keys():
        raise ArgumentError(f"{found[0]} is not an RL Zoo run's arguments (no algo and env)")
    return found[0].parent.name, args


def load_rl_zoo_run(run: Path, render_mode: str | None) -> tuple[Any, gym.Env]:
    """The final model of an RL Zoo run of RevDE or CMA-ES and its environment."""
    env_name, args = read_rl_zoo_args(run)
    algo = args["algo"]
    if algo not in ("revde", "cmaes"):
        raise ArgumentError(
            f"--run {run} is an RL Zoo run of {algo}, whose model file is a pickle: "
            "replay it with python -m rl_zoo3.enjoy"
        )
    path = run / f"{env_name}.zip"
    if not path.is_file():
        raise ArgumentError(f"--run {run} holds no {path.name}: it is still running or was killed")
    try:
        env = gym.make(args["env"], render_mode=render_mode, **(args.get("env_kwargs") or {}))
    except (gym.error.Error, TypeError, ValueError) as exc:
        raise ArgumentError(
            f"{run / env_name / 'args.yml'}: its env does not make ({exc})"
        ) from None
    try:
        return algorithm(algo).load(path, env=env, device="cpu"), env
    except ValueError as exc:
        raise ArgumentError(str(exc)) from None


def draws(
    model, env, n: int, speed: float | None = None, episode_steps: int | None = None
) -> Score:
    """Prints the score of ``model`` over ``n`` perturbed starts under ``env``'s physics
    (:func:`baselines.evaluate`, one batch, of ``episode_steps``: None for the env's time
    limit), beside the one episode's ``speed`` (cm/s) where given; returns the score."""
    physics = env.physics
    score = evaluate(model, env, n, episode_steps=episode_steps)
    shown = ", ".join(
        f"{v:.2f}" + (" (diverged)" if blew else "")
        for v, blew in zip(score.speeds, score.diverged)
    )
    print(f"{n} draws under {physics.integrator}:{physics.timestep!r}, cm/s: {shown}")
    line = f"perturbed starts: {score}"
    if speed:
        line += f"; {score.mean / speed:.0%} of the episode from the start state"
    print(line)
    return score


#: ``--video`` with no file name writes this file in the run folder.
DEFAULT_VIDEO = "gait.gif"


@command
def main(argv: list[str] | None = None) -> float:
    parser = Parser(prog="python -m baselines.enjoy", description=__doc__.splitlines()[0])
    parser.add_argument(
        "--run", required=True, help="a run folder of baselines.train or of baselines.rl_zoo"
    )
    parser.add_argument(
        "--video",
        nargs="?",
        const=DEFAULT_VIDEO,
        metavar="FILE",
        help="write the episode to FILE: .gif, .mp4 or .webp "
        f"(--video alone: <run>/{DEFAULT_VIDEO})",
    )
    parser.add_argument(
        "--draws",
        type=int,
        help="also score the controller over this many starts at once, every hinge "
        f"started uniformly within ±{NOISE_RAD:g} rad (20 for a score; default: none)",
    )
    args = parser.parse_args(argv)
    if args.draws is not None and not 2 <= args.draws <= MAX_DRAWS:
        raise ArgumentError(
            f"--draws must be in [2, {MAX_DRAWS}] (an interval needs two), got {args.draws}"
        )
    run = Path(args.run)
    if args.video == DEFAULT_VIDEO:
        args.video = str(run / DEFAULT_VIDEO)
    if args.video is not None:
        if Path(args.video).suffix.lower() not in VIDEO_SUFFIXES:
            raise ArgumentError(f"--video must end in .gif, .mp4 or .webp, got {args.video!r}")
        output_path("--video", args.video)
    render_mode = "rgb_array" if args.video is not None else None
    if not (run / "config.json").exists():  # read_run_config refuses all but a file
        if not run.is_dir() or read_rl_zoo_args(run) is None:
            raise ArgumentError(
                f"--run {run} is not a run folder (no config.json, nor RL Zoo's <env>/args.yml)"
            )
        model, env = load_rl_zoo_run(run, render_mode)
        return show(model, env, run, args, env.spec.max_episode_steps)
    config, ran = read_run_config(run)  # one line for a damaged file, before anything reads it
    if not (run / "model.zip").exists() or not (run / "best_params.npy").exists():
        why = (
            "it was interrupted before any evaluation finished"
            if ran.get("status") == "interrupted"
            else "it is still running or was killed"
        )
        raise ArgumentError(f"--run {run} holds no best_params.npy to replay: {why}")
    if ran.get("status") == "interrupted":
        print(
            f"{run} was interrupted after {ran.get('evaluations', 0)} evaluations: "
            "replaying the best so far"
        )
    env = make_env(config, render_mode=render_mode)
    model = load_model(config, run, env)
    model.policy.load_from_vector(read_best(config, model, run))
    return show(model, env, run, args, config.max_episode_steps)


def show(model, env: gym.Env, run: Path, args, episode_steps: int | None = None) -> float:
    """Replay ``model`` for one episode on ``env`` and print its speed; then the
    ``--draws`` and the ``--video`` where asked. Returns the speed, cm/s."""
    info, frames = replay(model, env, render=args.video is not None)
    speed = info["speed_cm_s"]
    seconds = env.unwrapped.data.time
    print(f"{run}: {speed:.3f} cm/s ({info['distance_from_origin']:.4f} m in {seconds:.0f} s)")
    if args.draws is not None:
        draws(model, env.unwrapped, args.draws, speed, episode_steps)
    if args.video is not None:
        try:
            print(f"wrote {write_video(frames, args.video, fps=env.metadata['render_fps'])}")
        except OSError as exc:
            raise ArgumentError(f"--video {args.video}: {exc}") from None
    env.close()
    return speed


if __name__ == "__main__":
    sys.exit(0 if main() is not None else 1)
