"""Steps per second of the batched vector environments against Gymnasium's and SB3's.

    python -m benchmarks.vector_speed                   # spider, paper and fast, N = 1, 10, 64
    python -m benchmarks.vector_speed --num-envs 10 --physics fast --seconds 2
    python -m benchmarks.vector_speed --physics paper:timestep=0.001,integrator=euler

For every physics and number of environments N, in one run and with the same random
targets (uniform in [-1, 1], seeded), seven ways of stepping N copies of one robot are
timed, alternating, ``--repeats`` times each (median shown):

=================  ===============================================================
path               what steps the N environments
=================  ===============================================================
bare batch         ``mujoco.batch.Batch(model, N)``: write ``ctrl``, ``step(nstep=
                   frame_skip)``, reset every 150 control steps; the simulator alone
ModBotVectorEnv    ``gym.make_vec(id, N)`` (the vector entry point, same-step reset)
SyncVectorEnv      ``gym.make_vec(id, N, vectorization_mode="sync")``
AsyncVectorEnv     ``gym.make_vec(id, N, vectorization_mode="async")``, one process each
ModBotVecEnv       ``baselines.make_vec_env(id, N)``, SB3's API over the same batch
DummyVecEnv        SB3, Monitor-wrapped ``gym.make`` environments one after another
SubprocVecEnv      SB3, one process per environment
=================  ===============================================================

The Gymnasium vectors run with ``autoreset_mode=SAME_STEP``, so that every call steps
all N simulations, as SB3's do. A measurement steps for at least ``--seconds`` and
``--min-steps`` control steps after one untimed step; processes are started, and every
environment reset, before the clock starts. The paths with a process per environment
run only up to ``--max-processes`` environments (each process holds its own Python,
MuJoCo and, for SB3, torch: about 0.3 GB). MuJoCo's batch uses every core
(``nthread=0``). The physics is a preset name (``fast``, ``paper``, ...) with optional
overrides, ``name:key=value,...``.
"""

from __future__ import annotations

import ast
import time
from collections.abc import Callable

import gymnasium as gym
import mujoco
import mujoco.batch
import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

from baselines import make_vec_env
from baselines.ppo import make_vec_env_for
from benchmarks._machine import machine_line
from modbot_gym import MAX_EPISODE_STEPS, PHYSICS_PRESETS, SUITE_SPECS, ModBotEnv, env_id
from modbot_gym.cli import ArgumentError, Parser, add_robots, command, key_values

PROCESS_PATHS = ("AsyncVectorEnv", "SubprocVecEnv")
PATHS = (
    "bare batch",
    "ModBotVectorEnv",
    "SyncVectorEnv",
    "AsyncVectorEnv",
    "ModBotVecEnv",
    "DummyVecEnv",
    "SubprocVecEnv",
)


def physics_kwargs(text: str) -> dict[str, object]:
    """A preset name or ``"name:key=value,..."`` as ModBotEnv keyword arguments."""
    name, _, overrides = text.partition(":")
    if name not in PHYSICS_PRESETS:
        raise ArgumentError(f"--physics {text!r}: choose a preset, {', '.join(PHYSICS_PRESETS)}")
    kwargs: dict[str, object] = {"physics": name}
    try:
        items = key_values(overrides, text)
    except ValueError as exc:
        raise ArgumentError(f"--physics {exc}") from None
    for key, value in items.items():
        try:
            kwargs[key] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            kwargs[key] = value
    try:
        ModBotEnv("C[F:H0]", **kwargs)  # every bad kwarg fails here, with its name
    except (TypeError, ValueError) as exc:
        raise ArgumentError(f"--physics {text!r}: {exc}") from None
    return kwargs


def steps_per_second(
    step: Callable[[np.ndarray], object], targets: np.ndarray, seconds: float, min_steps: int
) -> float:
    """Environment steps per second of ``step`` over the (T, N, hinges) ``targets``."""
    step(targets[0])  # untimed: first-call costs
    count, start = 0, time.perf_counter()
    while count < min_steps or time.perf_counter() - start < seconds:
        count += 1
        step(targets[count % len(targets)])
    return count * targets.shape[1] / (time.perf_counter() - start)


def bare_batch(env: ModBotEnv, n: int) -> tuple[Callable, Callable]:
    batch = mujoco.batch.Batch(env.model, nsim=n, nthread=0)
    ctrl = batch.bind("ctrl")
    calls = [0]

    def step(action: np.ndarray) -> None:
        if calls[0] % MAX_EPISODE_STEPS == 0:
            batch.reset()
        calls[0] += 1
        ctrl[:] = action
        batch.step(nstep=env.frame_skip)

    return step, batch.reset


def build(path: str, robot: str, n: int, kwargs: dict) -> tuple[Callable, Callable, Callable]:
    """(step, reset, close) of one path for ``n`` environments."""
    same = {"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP}
    if path == "bare batch":
        step, reset = bare_batch(ModBotEnv(SUITE_SPECS[robot], **kwargs), n)
        return step, reset, lambda: None
    if path in ("ModBotVectorEnv", "SyncVectorEnv", "AsyncVectorEnv"):
        if path == "ModBotVectorEnv":
            venv = gym.make_vec(env_id(robot), n, **same, **kwargs)
        else:
            mode = "sync" if path == "SyncVectorEnv" else "async"
            extra = {"context": "forkserver"} if mode == "async" else {}
            venv = gym.make_vec(
                env_id(robot), n, vectorization_mode=mode, vector_kwargs={**same, **extra}, **kwargs
            )
        return venv.step, lambda: venv.reset(seed=0), venv.close
    if path == "ModBotVecEnv":
        venv = make_vec_env(robot, n, seed=0, env_kwargs=kwargs)
    else:
        cls = DummyVecEnv if path == "DummyVecEnv" else SubprocVecEnv
        venv = make_vec_env_for(robot, n, seed=0, vec_env_cls=cls, env_kwargs=kwargs)
    return venv.step, venv.reset, venv.close


@command
def main(argv: list[str] | None = None) -> None:
    parser = Parser(prog="python -m benchmarks.vector_speed", description=__doc__.splitlines()[0])
    add_robots(parser, "--robot", "spider")
    parser.add_argument(
        "--physics",
        nargs="+",
        default=["paper", "fast"],
        metavar="PRESET[:KEY=VALUE,...]",
        help="the physics to time, space-separated (default paper fast)",
    )
    parser.add_argument("--num-envs", nargs="+", type=int, default=[1, 10, 64])
    parser.add_argument("--paths", nargs="+", default=list(PATHS), choices=PATHS)
    parser.add_argument("--seconds", type=float, default=1.0, help="per measurement")
    parser.add_argument("--min-steps", type=int, default=3, help="control steps per measurement")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--max-processes", type=int, default=10, help="most environments of a process-based path"
    )
    args = parser.parse_args(argv)
    if min(args.num_envs) < 1:
        raise ArgumentError(f"--num-envs must be >= 1, got {min(args.num_envs)}")
    settings = {text: physics_kwargs(text) for text in args.physics}

    print(f"{machine_line()}\n{args.robot}: env steps/s, median of {args.repeats}")
    for text, kwargs in settings.items():
        env = ModBotEnv(SUITE_SPECS[args.robot], **kwargs)
        print(f"\nphysics {text}: {kwargs}, {env.frame_skip} MuJoCo steps per control step")
        ratios = [p for p in ("ModBotVectorEnv", "ModBotVecEnv") if p in args.paths]
        if "bare batch" not in args.paths:
            ratios = []
        header = "".join(f"{p:>16}" for p in args.paths)
        header += "".join(f"{p.removeprefix('ModBot') + '/bare':>16}" for p in ratios)
        print(f"{'N':>4}  {header}")
        for n in args.num_envs:
            rng = np.random.default_rng(0)
            targets = rng.uniform(-1, 1, (MAX_EPISODE_STEPS, n, env.num_hinges)).astype(np.float32)
            paths = [p for p in args.paths if n <= args.max_processes or p not in PROCESS_PATHS]
            built = {p: build(p, args.robot, n, kwargs) for p in paths}
            for _, reset, _ in built.values():
                reset()
            rates: dict[str, list[float]] = {p: [] for p in paths}
            for _ in range(args.repeats):
                for path, (step, _, _) in built.items():
                    rates[path].append(
                        steps_per_second(step, targets, args.seconds, args.min_steps)
                    )
            for _, _, close in built.values():
                close()
            median = {p: float(np.median(r)) for p, r in rates.items()}
            row = "".join(f"{median[p]:16.1f}" if p in median else f"{'-':>16}" for p in args.paths)
            row += "".join(f"{median[p] / median['bare batch']:16.2f}" for p in ratios)
            print(f"{n:>4}  {row}", flush=True)
    print(f"\n'-': a process per environment, not run above {args.max_processes}")
    print(machine_line("at the end"))


if __name__ == "__main__":
    main()
