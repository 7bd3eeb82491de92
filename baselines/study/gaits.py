"""One robot's learned gaits, drawn: where each framework's learned controller takes the core.

    python -m baselines.study gaits --db study.sqlite --robot spider --out gaits_spider.png
    python -m baselines.study gaits --db study.sqlite --robot spider --video spider.mp4
    python -m baselines.study gaits --db study.sqlite --gallery docs/gallery  # every robot

For every framework of the study, the run of ``repetition`` on ``robot`` has its learned
controller replayed as ``baselines.study replay`` does (:func:`~baselines.study.replay.
trace_controller`): draw 0 from the start state, draws 1 to ``draws`` (default
:data:`GAIT_DRAWS`) with every hinge started uniformly within ±``NOISE_RAD`` rad (the
first starts of the honest score), under its own integration, its framework's (or
``integration``). The top
row draws the core's path seen from above, the bottom row its distance from the start
over the episode. Where the paths of draw 0 and the perturbed draws part, the gait is
chaotic: a run's best fitness in learning (draw 0 of a RevDE run) is one of its spread.
With ``--video``, draw 0 of each framework is also rendered side by side
(:func:`gait_video`), from the very states the figure draws. With ``--gallery``, each
framework's best run on every robot is rendered walking, on one page
(:mod:`baselines.study.gallery`).

Cost: ``draws`` + 1 30 s episodes per framework in one batch, 30,000 MuJoCo steps each under
Euler 1 ms (60,000 under RK4 0.5 ms): seconds a robot.
The video renders a frame a control step, 151 a framework for 30 s: about 40 s for three
at 320 x 240 through software EGL on a 2-core machine.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from tqdm.auto import tqdm

import modbot_gym
from baselines import train
from baselines.frameworks import FRAMEWORKS
from baselines.scoring import MAX_DRAWS, NOISE_RAD
from baselines.study.database import Database, DatabaseError
from baselines.study.episodes import (
    Trace,
    check_integration,
    integration_label,
    learned_model,
    own_integration,
    trace_controller,
)
from baselines.study.worker import single_threaded
from modbot_gym.cli import integer
from modbot_gym.env import ModBotEnv

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["GAIT_DRAWS", "Gait", "gait_figure", "gait_video", "trace_gaits"]

#: Perturbed starts drawn per run, besides draw 0: a figure of five paths a panel.
GAIT_DRAWS = 4


@dataclass(frozen=True)
class Gait:
    """One run's learned controller, traced.

    Attributes:
        framework: the run's framework.
        robot: its robot.
        best_fitness: its best fitness in learning, m.
        trace: its replays, step by step.
        config: the run's config (its body and physics).
        integration: ``integrator:timestep`` the replays ran under.
    """

    framework: str
    robot: str
    best_fitness: float
    trace: Trace
    config: train.TrainConfig
    integration: str

    @property
    def seconds(self) -> float:
        """An episode's length, s."""
        return self.config.max_episode_steps * self.trace.control_period

    @property
    def best_cm_s(self) -> float:
        """Its best speed in learning, cm/s."""
        return float(modbot_gym.speed_cm_s(self.best_fitness, self.seconds))

    @property
    def draw0_cm_s(self) -> float:
        """The speed of draw 0, from the start state, cm/s."""
        return float(modbot_gym.speed_cm_s(self.trace.distance[-1, 0], self.seconds))

    @property
    def replayed_cm_s(self) -> float:
        """The mean speed of the perturbed draws (draw 1 and on), cm/s: a run's replayed
        speed, as in the report."""
        return float(modbot_gym.speed_cm_s(self.trace.distance[-1, 1:].mean(), self.seconds))


def _learned_runs(db: Database, robot: str, repetition: int) -> list[tuple[str, str, int]]:
    """The runs of ``repetition`` on ``robot``, one a framework in the study's order, that
    are done and stored a controller."""
    rows = db.run_table()
    robots = list(dict.fromkeys(row[1] for row in rows))
    if robot not in robots:
        known = ", ".join(robots) or "none"
        raise DatabaseError(f"{db.path} has no robot {robot!r}; it has {known}")
    done = {row[:3] for row in rows if row[3] == "done"}
    keys = [
        (f, robot, repetition)
        for f in dict.fromkeys(row[0] for row in rows)
        if (f, robot, repetition) in done and db.controller((f, robot, repetition)) is not None
    ]
    if not keys:
        raise DatabaseError(
            f"{db.path} has no done run of {robot} at repetition {repetition} "
            "with a stored controller"
        )
    return keys


def trace_gaits(
    db_path: str | Path,
    robot: str,
    repetition: int = 0,
    integration: str | None = None,
    draws: int = GAIT_DRAWS,
) -> tuple[list[Gait], str]:
    """Trace the learned controller of every framework's run ``repetition`` on ``robot``.

    Returns the gaits, in the study's framework order (those whose run is done and
    stored a controller), and the integration they ran under: ``integration``, or by
    default each run's own, its framework's, in one name
    (:func:`~baselines.study.episodes.integration_label`).

    Raises:
        FieldError: a bad ``draws``, ``repetition`` or ``integration``, named.
        DatabaseError: the study has no such robot, or no done run of it at
            ``repetition`` with a controller.
    """
    integer("draws", draws, 1, MAX_DRAWS + 1)
    integer("repetition", repetition, 0)
    if integration is not None:
        check_integration(integration, "integration")
    with Database(db_path, readonly=True) as db:
        settings = db.settings()
        keys = _learned_runs(db, robot, repetition)
        under = {key[0]: integration or own_integration(settings, key[0]) for key in keys}
        gaits = [trace_gait(db, key, under[key[0]], draws) for key in keys]
    return gaits, integration_label(under, own_integration(settings))


def trace_gait(
    db: Database, key: tuple[str, str, int], integration: str, draws: int = GAIT_DRAWS
) -> Gait:
    """The learned controller of the done run ``key`` (framework, robot, repetition) of an
    open study, traced under ``integration`` from draw 0 and ``draws`` perturbed starts."""
    with single_threaded():
        config, model = learned_model(db, key)
        trace = trace_controller(model, config, integration, draws)
    return Gait(key[0], key[1], db.best_fitness(key), trace, config, integration)


def gait_video(
    gaits: list[Gait], width: int = 320, height: int = 240, *, progress: bool = False
) -> tuple[list[np.ndarray], float]:
    """Draw 0 of each gait (its episode from the start state) rendered side by side by the
    camera that follows the core, one frame per control step, under a strip naming
    each; returns the frames and their rate (frames per second of simulated time).

    The frames are rendered from the traced states, so they show the very episode that
    the figure draws and that the study's replays stored. A draw that diverged shows its
    last state before it did. ``progress`` shows a bar of the frames rendered.
    """
    tiles = []
    bar = tqdm(total=sum(len(g.trace.qpos) for g in gaits), desc="rendering", unit="frame",
               disable=not progress)  # fmt: skip
    for gait in gaits:
        integrator, timestep = check_integration(gait.integration)
        kwargs = {**gait.config.env_arguments(), "integrator": integrator, "timestep": timestep}
        env = ModBotEnv(
            gait.config.body, render_mode="rgb_array", width=width, height=height, **kwargs
        )
        frames = []
        for qpos, alive in zip(gait.trace.qpos[:, 0], gait.trace.alive[:, 0]):
            if alive or not frames:
                env.data.qpos[:] = qpos
                mujoco.mj_forward(env.model, env.data)
                frames.append(env.render())
            else:
                frames.append(frames[-1])
            bar.update()
        env.close()
        tiles.append(frames)
    bar.close()
    labels = [f"{FRAMEWORKS[g.framework].label}: {g.draw0_cm_s:.1f} cm/s" for g in gaits]
    header = _strip(labels, width, f"{gaits[0].robot}, draw 0, {_under(gaits)}")
    steps = max(len(frames) for frames in tiles)  # a diverged episode may end early
    video = [
        np.concatenate(
            [header, np.concatenate([f[min(t, len(f) - 1)] for f in tiles], axis=1)], axis=0
        )
        for t in range(steps)
    ]
    return video, 1.0 / gaits[0].trace.control_period


def _under(gaits: list[Gait]) -> str:
    """The integration the gaits ran under, in one name: the one they share, or the one
    most have with the others after it (:func:`~baselines.study.episodes.integration_label`)."""
    return integration_label({g.framework: g.integration for g in gaits})


def _strip(labels: list[str], width: int, title: str) -> np.ndarray:
    """A white strip, ``width`` px a label, with the labels centred and a title."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    dpi = 100
    fig = Figure(figsize=(width * len(labels) / dpi, 40 / dpi), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    for k, label in enumerate(labels):
        fig.text((k + 0.5) / len(labels), 0.62, label, ha="center", va="center", fontsize=10)
    fig.text(0.5, 0.18, title, ha="center", va="center", fontsize=7, color="0.35")
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def gait_figure(gaits: list[Gait]) -> Figure:
    """Two rows, a column per framework: the core's path from above, and its distance
    from the start over the episode; draw 0 black, the perturbed draws in colour."""
    from matplotlib import colormaps
    from matplotlib.figure import Figure

    fig = Figure(figsize=(3.6 * len(gaits), 6.4), layout="constrained")
    axes = fig.subplots(2, len(gaits), squeeze=False)
    reach = max(float(np.abs(g.trace.xy).max()) for g in gaits) * 1.08 or 0.1
    farthest = max(float(g.trace.distance.max()) for g in gaits) * 1.05 or 0.1
    for column, gait in enumerate(gaits):
        top, bottom = axes[0, column], axes[1, column]
        draws = gait.trace.xy.shape[1]
        colours = colormaps["viridis"](np.linspace(0.15, 0.85, max(draws - 1, 1)))
        time = np.arange(len(gait.trace.distance)) * gait.trace.control_period
        perturbed = "draw 1 (perturbed)" if draws == 2 else f"draws 1–{draws - 1} (perturbed)"
        for draw in reversed(range(draws)):  # draw 0 on top
            style = (
                {"color": "black", "linewidth": 1.8, "label": "draw 0 (start state)"}
                if draw == 0
                else {
                    "color": colours[draw - 1],
                    "linewidth": 1.0,
                    "alpha": 0.9,
                    "label": perturbed if draw == 1 else None,
                }
            )
            live = gait.trace.alive[:, draw]  # a diverged draw is drawn up to its last live step
            path, distance = gait.trace.xy[live, draw], gait.trace.distance[live, draw]
            top.plot(path[:, 0], path[:, 1], **style)
            bottom.plot(time[live], distance, **style)
            if gait.trace.diverged[draw]:
                cross = {"color": style["color"], "markersize": 10, "mew": 2, "zorder": 5}
                top.plot(*path[-1], "x", **cross)
                bottom.plot(time[live][-1], distance[-1], "x", **cross)
        top.plot(0, 0, "o", color="black", markersize=4)
        top.set(xlim=(-reach, reach), ylim=(-reach, reach), aspect="equal", xlabel="x (m)")
        top.set_title(
            f"{FRAMEWORKS[gait.framework].label}\nbest in learning {gait.best_cm_s:.1f} cm/s, "
            f"replayed {gait.replayed_cm_s:.1f}",
            fontsize=9,
        )
        bottom.set(xlim=(0, time[-1]), ylim=(0, farthest), xlabel="time (s)")
    axes[0, 0].set_ylabel("y (m)")
    axes[1, 0].set_ylabel("distance from the start (m)")
    axes[1, 0].legend(fontsize=7, loc="upper left")
    first = gaits[0]
    fig.suptitle(
        f"{first.robot}: the core's path under {_under(gaits)} from the start state "
        f"(draw 0) and from starts with every hinge within ±{NOISE_RAD:g} rad (x: diverged)",
        fontsize=9,
    )
    return fig
