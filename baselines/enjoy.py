"""Replay the best controller of a training run for one episode.

    python -m baselines.enjoy --run logs/revde_cpg/Spider_1
    python -m baselines.enjoy --run logs/ppo_drl/Snake_2 --video gait.mp4

Loads the run's model and its best parameters, runs one deterministic episode on the
run's body and physics, and prints the speed in cm/s. For the deterministic controllers
(CPG and ANN) that is the best fitness logged during training; for PPO it is the mean
action of the policy that produced the best episode, which sampled its actions.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from baselines.train import ALGORITHMS, TrainConfig, load_best, make_env
from baselines.video import replay, write_video
from modbot_gym.cli import ArgumentError, Parser


def main(argv: list[str] | None = None) -> float:
    parser = Parser(prog="python -m baselines.enjoy", description=__doc__.splitlines()[0])
    parser.add_argument("--run", required=True, help="a run folder written by baselines.train")
    parser.add_argument("--video", help="write the episode to this .gif or .mp4 file")
    args = parser.parse_args(argv)

    run = Path(args.run)
    if not (run / "config.json").is_file():
        raise ArgumentError(f"--run {run} is not a run folder (no config.json)")
    written = json.loads((run / "config.json").read_text())
    ran = written.get("ran", {})
    if not (run / "model.zip").is_file() or not (run / "best_params.npy").is_file():
        why = (
            "it was interrupted before any evaluation finished"
            if ran.get("status") == "interrupted"
            else "it is still running or was killed"
        )
        raise ArgumentError(f"--run {run} holds no best_params.npy to replay: {why}")
    if args.video and Path(args.video).suffix.lower() not in (".gif", ".mp4"):
        raise ArgumentError(f"--video must end in .gif or .mp4, got {args.video!r}")
    if ran.get("status") == "interrupted":
        print(
            f"{run} was interrupted after {ran.get('evaluations', 0)} evaluations: "
            "replaying the best so far"
        )
    config = TrainConfig(**written["config"])
    env = make_env(config, render_mode="rgb_array" if args.video else None)
    model = ALGORITHMS[config.algo].load(run / "model.zip", device="cpu")
    load_best(model, np.load(run / "best_params.npy"))
    info, frames = replay(model, env, render=bool(args.video))
    speed = info["speed_cm_s"]
    seconds = env.unwrapped.data.time
    print(f"{run}: {speed:.3f} cm/s ({info['distance_from_origin']:.4f} m in {seconds:.0f} s)")
    if args.video:
        print(f"wrote {write_video(frames, args.video, fps=env.metadata['render_fps'])}")
    env.close()
    return speed


if __name__ == "__main__":
    sys.exit(0 if main() is not None else 1)
