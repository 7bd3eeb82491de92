"""Wall time of one 30 s evaluation for every robot and physics preset.

    python -m benchmarks.cost_table                      # all 20 robots, every preset
    python -m benchmarks.cost_table --robots gecko spider --repeats 5

One evaluation is one 150-step episode of the Gymnasium environment, driven by a fixed
sine gait (the cost of stepping hardly depends on the controller), on one core. Prints
min / median / max over the repeats, in seconds, and the MuJoCo steps per second. An
episode that diverges stops there (as in learning) and its robot is left out of the mean.
"""

from __future__ import annotations

import time

import numpy as np

from benchmarks._machine import machine_line
from modbot_gym import MAX_EPISODE_STEPS, PHYSICS_PRESETS, SUITE_SPECS, ModBotEnv
from modbot_gym.cli import NamesAction, Parser, add_robots, command
from modbot_gym.task import CONTROL_PERIOD


def sine_gait(num_hinges: int, steps: int = MAX_EPISODE_STEPS) -> np.ndarray:
    """Targets (steps, num_hinges), rad: a 0.8 Hz sine with a phase shift per hinge."""
    t = np.arange(steps)[:, None] * CONTROL_PERIOD
    return np.sin(2 * np.pi * 0.8 * t + np.arange(num_hinges)[None, :])


def time_episode(env, actions: np.ndarray) -> tuple[float, int]:
    """Seconds of one episode of ``env`` (a ModBotEnv or any wrapper of it) under
    ``actions``, and the control steps it ran: an episode that terminates (its
    simulation diverged) stops there, as a learner's evaluation does."""
    env.reset(seed=0)
    start = time.perf_counter()
    steps = 0
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        steps += 1
        if terminated or truncated:
            break
    return time.perf_counter() - start, steps


#: Evaluations of the paper's study: 3 frameworks x 20 robots x 20 repetitions x 1000.
STUDY_EVALUATIONS = 3 * 20 * 20 * 1000


@command
def main(argv: list[str] | None = None) -> None:
    parser = Parser(prog="python -m benchmarks.cost_table", description=__doc__.splitlines()[0])
    add_robots(parser)
    parser.add_argument(
        "--physics",
        nargs="+",
        action=NamesAction,
        names=PHYSICS_PRESETS,
        what="physics preset",
        default=list(PHYSICS_PRESETS),
        metavar="PRESET",
        help="the presets to time, a,b or a b, or all (default all)",
    )
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)

    print(machine_line(), flush=True)
    header = f"{'robot':<11}{'physics':<10}{'min s':>8}{'median s':>10}{'max s':>8}{'steps/s':>10}"
    print(header)
    print("-" * len(header))
    medians: dict[str, list[float]] = {p: [] for p in args.physics}
    diverged: dict[str, list[str]] = {p: [] for p in args.physics}
    for name in args.robots:
        for preset in args.physics:
            env = ModBotEnv(SUITE_SPECS[name], physics=preset)
            actions = sine_gait(env.num_hinges)
            runs = [time_episode(env, actions) for _ in range(args.repeats)]
            times = np.array([seconds for seconds, _ in runs])
            ran = runs[0][1]
            med = float(np.median(times))
            line = (
                f"{name:<11}{preset:<10}{times.min():8.3f}{med:10.3f}{times.max():8.3f}"
                f"{ran * env.frame_skip / med:10.0f}"
            )
            if ran < MAX_EPISODE_STEPS:  # not a 30 s evaluation: left out of the mean
                line += f"  diverged at control step {ran}"
                diverged[preset].append(name)
            else:
                medians[preset].append(med)
            print(line)
    print()
    for preset, values in medians.items():
        left_out = (
            f", leaving out {', '.join(diverged[preset])} (diverged)" if diverged[preset] else ""
        )
        mean = f"{np.mean(values):.3f} s" if values else "no robot ran 30 s"
        print(f"mean over robots, {preset}: {mean} per 30 s evaluation{left_out}")
    # The paper's study: 3 frameworks x 20 robots x 20 repetitions x 1000 evaluations.
    for preset, values in medians.items():
        if values:
            hours = STUDY_EVALUATIONS * float(np.mean(values)) / 3600
            print(
                f"projected paper study ({STUDY_EVALUATIONS:,} evaluations), {preset}: "
                f"{hours:,.0f} core-hours of simulation"
            )
    if len(medians) > 1 and all(medians.values()):
        first, *others = medians
        for other in others:
            ratio = np.mean(medians[other]) / np.mean(medians[first])
            print(f"{other} costs {ratio:.1f}x {first} (means over the robots each ran)")
    print(machine_line("at the end"))


if __name__ == "__main__":
    main()
