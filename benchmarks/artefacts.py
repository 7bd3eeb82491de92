"""What each artefact of the paper's runs does to one gait: the core's path, drawn.

    python -m benchmarks.artefacts --out docs/artefacts.png
    python -m benchmarks.artefacts --robot spider --gaits 20 --out /tmp/spider.png

The fastest of ``--gaits`` random CPGs of a robot under the paper's model is run once
more, open loop, with every artefact of the paper's runs alone and all together (the
conditions of :mod:`benchmarks.screen`), and the figure draws the core's path on the floor
(left) and its distance from the start point over the 30 s (right), one line a condition.
It prints each condition's final distance and the free joint's spring force there (1 N/m
times the distance) beside the robot's weight, which the floor's friction (coefficient 1)
sets against any horizontal push.
Cost: ``--gaits`` + 7 evaluations of 30 s.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from baselines.controllers import CpgController
from baselines.evaluation import BatchEvaluator
from benchmarks.screen import CONDITIONS, setting
from modbot_gym import SUITE, SUITE_SPECS, ModBotEnv
from modbot_gym.cli import Parser, add_robots, command, image_path, parse_integration
from modbot_gym.files import save_figure
from modbot_gym.model import AS_RUN_STIFFNESS

GRAVITY = 9.81
STYLES = {
    "paper": ("black", "-"),
    "root-spring": ("tab:red", "-"),
    "hinge-springs": ("tab:orange", "--"),
    "core-density": ("tab:brown", ":"),
    "cpg-damping": ("tab:blue", "--"),
    "cpg-code": ("tab:green", ":"),
    "as-run": ("tab:purple", "-"),
}


def paths(robot: str, gaits: int, integration: str) -> tuple[dict[str, np.ndarray], float]:
    """Per condition, the core's (150, 2) xy path, m, of the fastest random CPG under
    ``paper``; and the robot's weight under the paper's model, N."""
    integrator, timestep, _ = parse_integration(integration)

    def run(condition: str, params: np.ndarray) -> tuple[np.ndarray, ModBotEnv]:
        env_kwargs, cpg_kwargs = setting("cpg-revde", condition)
        env = ModBotEnv(SUITE_SPECS[robot], integrator=integrator, timestep=timestep,
                        **env_kwargs)  # fmt: skip
        cpg = CpgController.from_body(env.body, **cpg_kwargs)
        result = BatchEvaluator(env).evaluate(cpg, params, record=True)
        return result, env

    first = CpgController.from_body(ModBotEnv(SUITE_SPECS[robot]).body)
    population = first.sample_initial_population(np.random.default_rng(SUITE.index(robot)), gaits)
    result, env = run("paper", population)
    best = population[int(np.argmax(result.fitness))][None]
    out = {}
    for condition in CONDITIONS:
        record = run(condition, best)[0].record
        out[condition] = record.xy[0, 1:]  # after each step; the core starts at the origin
    weight = float(env.model.body_mass.sum()) * GRAVITY
    return out, weight


def figure(robot: str, tracks: dict[str, np.ndarray], control_period: float):
    """The paths (left) and distances from the start (right), one line a condition."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.4))
    time = np.arange(1, len(next(iter(tracks.values()))) + 1) * control_period
    for condition, xy in tracks.items():
        colour, style = STYLES[condition]
        xy = np.vstack([np.zeros(2), xy])
        left.plot(xy[:, 0], xy[:, 1], color=colour, ls=style, lw=1.6, label=condition)
        right.plot(np.r_[0.0, time], np.linalg.norm(xy, axis=1), color=colour, ls=style, lw=1.6)
    left.plot(0, 0, "ko", ms=5)
    left.set(xlabel="x, m", ylabel="y, m", title=f"{robot}: the core's path, 30 s")
    left.set_aspect("equal", adjustable="datalim")
    right.set(xlabel="time, s", ylabel="distance from the start, m",
              title="the same gait under each artefact")  # fmt: skip
    left.legend(fontsize=8, loc="best")
    for ax in (left, right):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


@command
def main(argv: list[str] | None = None) -> dict[str, np.ndarray]:
    parser = Parser(prog="python -m benchmarks.artefacts", description=__doc__.splitlines()[0])
    add_robots(parser, "--robot", default="gecko")
    parser.add_argument("--gaits", type=int, default=20, help="random CPGs to pick from")
    parser.add_argument("--integration", default="euler:0.001", metavar="INTEGRATOR:TIMESTEP")
    parser.add_argument("--out", default="docs/artefacts.png", help="the figure (png, svg, pdf)")
    args = parser.parse_args(argv)
    out = image_path("--out", args.out)
    tracks, weight = paths(args.robot, args.gaits, args.integration)
    print(f"{args.robot}, the fastest of {args.gaits} random CPGs under paper; "
          f"the robot weighs {weight:.1f} N")  # fmt: skip
    for condition, xy in tracks.items():
        distance = float(np.linalg.norm(xy[-1]))
        line = f"  {condition:<14} {distance:6.3f} m from the start after 30 s"
        if CONDITIONS[condition].get("root_stiffness"):
            pull = AS_RUN_STIFFNESS * distance
            line += f"; the free joint's spring pulls back with {pull:.2f} N there"
        print(line)
    fig = figure(args.robot, tracks, ModBotEnv(SUITE_SPECS[args.robot]).control_period)
    out.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, out, dpi=110)
    print(f"wrote {out}")
    return tracks


if __name__ == "__main__":
    main()
