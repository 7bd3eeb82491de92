"""A gallery of gaits: every robot's best controller of each framework, walking, on one page.

    gunzip -k docs/study/study.sqlite.gz
    python -m baselines.study gaits --db docs/study/study.sqlite --gallery docs/gallery

For every robot of the study and every framework, the run whose learned controller has
the highest honest score (:func:`best_runs`: the mean speed of its perturbed replays
under its own integration, its framework's, from the starts of :func:`baselines.scoring.
start_offsets`, as ``study replay`` stored them) is traced again (:func:`~baselines.
study.gaits.trace_gait`) and its draw 0, the episode from the environment's start state,
rendered as an animated WebP (:func:`gait_clip`): the camera that follows the core, the
core's path drawn on the floor in the framework's colour as it goes. :func:`write_gallery`
writes the clips into a folder and, beside it, a Markdown page of the same name
(``docs/gallery`` -> ``docs/gallery.md``, the images as ``gallery/<robot>-<framework>.webp``)
that gives each clip its run, its best speed in learning, its honest score and the
clip's own speed.

Cost: a clip is two 30 s episodes (draw 0 and one perturbed draw) and a frame rendered
every ``every`` control steps. At 240 x 180 px and every 3rd of the 150 steps, the
committed gallery's 60 clips (docs/gallery) took 40 min 33 s of wall time and 7 min 9 s
of CPU through software EGL, under ``nice -n 10`` on a 2-core machine whose load average
was 10 to 15 from other jobs (13 min 15 s, 6 min 53 s of CPU, when it was about 6): 6.5
MB in all, 79 to 127 kB a clip. The same study gives the same clips, byte for byte.
"""

from __future__ import annotations

import itertools
import shlex
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from tqdm.auto import tqdm

import modbot_gym
from baselines.frameworks import FRAMEWORKS
from baselines.scoring import NOISE_RAD, SEED
from baselines.study.database import Database, DatabaseError, Integrations
from baselines.study.episodes import (
    check_integration,
    integration_label,
    own_integration,
    own_integrations,
)
from baselines.study.gaits import Gait, trace_gait
from baselines.video import write_video
from modbot_gym.cli import integer
from modbot_gym.env import ModBotEnv
from modbot_gym.files import make_folder, write_file

__all__ = ["Pick", "best_runs", "gait_clip", "gallery_page", "write_gallery"]

#: A clip's frame size, px: three side by side fit a documentation page.
WIDTH, HEIGHT = 240, 180
#: Control steps a frame: every 3rd of the episode's 150, 51 frames.
EVERY = 3
#: Frames a second of a clip: 51 frames at 10 play the 30 s episode in 5 s, 6x real time.
FPS = 10.0
#: The path's width on the floor, m, and its height above it.
PATH_WIDTH, PATH_Z = 0.006, 0.002


@dataclass(frozen=True)
class Pick:
    """A framework's best run on a robot by its honest score.

    Attributes:
        framework, robot, repetition: the run.
        honest_cm_s: its honest score: the mean speed of its perturbed replays, cm/s
            (a diverged draw scores 0).
        draws: the perturbed replays that score is the mean of.
        diverged: how many of them diverged.
    """

    framework: str
    robot: str
    repetition: int
    honest_cm_s: float
    draws: int
    diverged: int

    @property
    def key(self) -> tuple[str, str, int]:
        return self.framework, self.robot, self.repetition


def best_runs(
    db: Database,
    integration: Integrations,
    robots: Sequence[str] | None = None,
    *,
    noise: float = NOISE_RAD,
    seed: int = SEED,
) -> list[Pick]:
    """Each framework's best run on each robot (all of the study's, or ``robots``) by its
    honest score: the replays under ``integration`` (one, or one by framework) from starts
    of ``noise`` and ``seed``.

    Robots come in suite order, frameworks in :data:`~baselines.frameworks.FRAMEWORKS`
    order; among runs of equal score the first repetition wins. A run with no such
    replays is passed over.

    Raises:
        DatabaseError: a robot of ``robots`` has no run so replayed.
    """
    seconds = float(db.settings()["episode_seconds"])
    starts = db.replay_starts(integration)
    scored: dict[tuple[str, str], list[Pick]] = {}
    for key, (fitness, diverged) in sorted(db.replays(integration).items()):
        if starts.get(key) != (noise, seed) or len(fitness) < 2:
            continue
        speed = float(modbot_gym.speed_cm_s(fitness[1:].mean(), seconds))
        pick = Pick(*key, speed, len(fitness) - 1, int(diverged[1:].sum()))
        scored.setdefault(key[:2], []).append(pick)
    found = list(dict.fromkeys(robot for _, robot in scored))
    if not isinstance(integration, str):
        integration = integration_label(integration, own_integration(db.settings()))
    for robot in robots or ():
        if robot not in found:
            raise DatabaseError(
                f"{db.path} has no run of {robot!r} replayed under {integration} from "
                f"starts within ±{noise:g} rad (seed {seed}): run `python -m baselines.study "
                "replay` first"
            )
    suite = {name: k for k, name in enumerate(modbot_gym.SUITE)}
    chosen = sorted(robots or found, key=lambda r: (suite.get(r, len(suite)), r))
    return [
        max(scored[f, robot], key=lambda p: (p.honest_cm_s, -p.repetition))
        for robot in chosen
        for f in FRAMEWORKS
        if (f, robot) in scored
    ]


def gait_clip(
    gait: Gait, width: int = WIDTH, height: int = HEIGHT, every: int = EVERY
) -> list[np.ndarray]:
    """Draw 0 of ``gait`` rendered by the camera that follows the core, a frame every
    ``every`` control steps and the last step's too, with the core's path so far drawn
    on the floor in the framework's colour.

    The frames are rendered from the traced states (those the honest replays stored), so
    a draw that diverged holds its last live state.
    """
    from matplotlib.colors import to_rgba

    integer("every", every, 1)
    integrator, timestep = check_integration(gait.integration)
    kwargs = {**gait.config.env_arguments(), "integrator": integrator, "timestep": timestep}
    env = ModBotEnv(gait.config.body, render_mode="rgb_array", width=width, height=height, **kwargs)
    renderer = mujoco.Renderer(env.model, height, width)
    colour = np.array(to_rgba(FRAMEWORKS[gait.framework].colour), dtype=np.float32)
    qpos, alive = gait.trace.qpos[:, 0], gait.trace.alive[:, 0]
    last = int(np.flatnonzero(alive)[-1])  # the last live step
    path = qpos[: last + 1, :2]  # the core's xy: its free joint's first coordinates
    steps = sorted({*range(0, len(qpos), every), len(qpos) - 1})
    frames = []
    try:
        for t in steps:
            env.data.qpos[:] = qpos[min(t, last)]
            mujoco.mj_forward(env.model, env.data)
            renderer.update_scene(env.data, camera=env.camera)
            _draw_path(renderer.scene, path[: min(t, last) + 1], colour)
            frames.append(renderer.render())
    finally:
        renderer.close()
        env.close()
    return frames


def _draw_path(scene: mujoco.MjvScene, path: np.ndarray, rgba: np.ndarray) -> None:
    """Add the xy ``path`` to ``scene`` as capsules just above the floor, as many as the
    scene has room for."""
    for start, end in itertools.pairwise(path):
        if scene.ngeom >= scene.maxgeom:
            return
        if not np.any(end - start):
            continue
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3),
                            np.eye(3).ravel(), rgba)  # fmt: skip
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, PATH_WIDTH,
                             np.array([*start, PATH_Z]), np.array([*end, PATH_Z]))  # fmt: skip
        scene.ngeom += 1


@dataclass(frozen=True)
class Clip:
    """A rendered pick: its gait, and the image's path relative to the page."""

    pick: Pick
    gait: Gait
    image: str


def gallery_page(clips: list[Clip], integration: str, command: str, every: int, fps: float) -> str:
    """The gallery's Markdown: what it shows and the command that made it, then a table
    with a row per robot and a column per framework."""
    frameworks = [f for f in FRAMEWORKS if any(c.pick.framework == f for c in clips)]
    robots = list(dict.fromkeys(c.pick.robot for c in clips))
    first = clips[0]
    shared = len({c.gait.integration for c in clips}) == 1
    whose = "study's own integration" if shared else "frameworks' own integrations"
    seconds, period = first.gait.seconds, first.gait.trace.control_period
    speedup = every * period * fps  # simulated seconds a frame over shown seconds a frame
    lines = [
        "# A gallery of gaits",
        "",
        "For every robot of the study, the best controller of each framework, walking. "
        "*Best* is the run with the highest honest score: the mean speed of its learned "
        f"controller replayed from {first.pick.draws} starts with every hinge within "
        f"±{NOISE_RAD:g} rad, under the {whose} ({integration}), as "
        "`python -m baselines.study replay` stored them.",
        "",
        f"Each clip is that controller's episode from the start state (draw 0), all "
        f"{seconds:g} s of it at {speedup:g}× real time ({fps:g} frames a second, one every "
        f"{every} control steps), seen by the camera that follows the core; the core's path "
        "is drawn on the floor in the framework's colour. Under each clip: the run "
        "(its repetition), its best speed **in learning** (its best episode while it "
        "learned: for PPO a sampled one), its **honest** score, and the speed of the clip "
        "itself. A chaotic gait's clip can be faster or slower than its honest score: "
        "the clip is one start, the score the mean of many. A draw whose simulation "
        "diverged scores 0, and its clip holds its last state before it did.",
        "",
        "Written by",
        "",
        "```bash",
        command,
        "```",
        "",
        "| robot | " + " | ".join(FRAMEWORKS[f].label for f in frameworks) + " |",
        "|---|" + "---|" * len(frameworks),
    ]
    by_key = {(c.pick.robot, c.pick.framework): c for c in clips}
    for robot in robots:
        cells = [_cell(by_key[robot, f]) if (robot, f) in by_key else "–" for f in frameworks]
        lines.append(f"| **{robot}** | " + " | ".join(cells) + " |")
    lines += ["", "Speeds in cm/s."]
    return "\n".join(lines) + "\n"


def _cell(clip: Clip) -> str:
    pick, gait = clip.pick, clip.gait
    label = FRAMEWORKS[pick.framework].label
    diverged = f", {pick.diverged} of {pick.draws} diverged" if pick.diverged else ""
    shown = " (diverged)" if gait.trace.diverged[0] else ""
    return (
        f"![{pick.robot}, {label}]({clip.image})<br>run {pick.repetition}: in learning "
        f"{gait.best_cm_s:.1f}, honest **{pick.honest_cm_s:.1f}**{diverged}, "
        f"clip {gait.draw0_cm_s:.1f}{shown}"
    )


def write_gallery(
    db_path: str | Path,
    folder: str | Path,
    robots: Sequence[str] | None = None,
    *,
    width: int = WIDTH,
    height: int = HEIGHT,
    every: int = EVERY,
    fps: float = FPS,
    command: str | None = None,
    progress: bool = False,
) -> Path:
    """Render the gallery of ``db_path`` (every robot, or ``robots``) into ``folder`` and
    write its page beside it, ``folder`` + ``.md``; returns the page's path.

    ``command`` is the command line the page shows (default: the ``gaits --gallery`` one
    of these arguments). ``progress`` shows a bar of the clips rendered.

    Raises:
        DatabaseError: the study has no honest replays (of ``robots``).
    """
    folder = Path(folder)
    page = folder.with_name(folder.name + ".md")
    with Database(db_path, readonly=True) as db:
        own = own_integrations(db.settings(), FRAMEWORKS)  # each run's own, its framework's
        integration = integration_label(own, own_integration(db.settings()))
        picks = best_runs(db, own, robots)
        if not picks:
            raise DatabaseError(
                f"{db.path} has no run replayed under {integration} from starts within "
                f"±{NOISE_RAD:g} rad: run `python -m baselines.study replay` first"
            )
        make_folder(folder)
        clips = []
        for pick in tqdm(picks, desc="gallery", unit="clip", disable=not progress):
            gait = trace_gait(db, pick.key, own[pick.framework], draws=1)
            name = f"{pick.robot}-{pick.framework}.webp"
            write_video(gait_clip(gait, width, height, every), folder / name, fps)
            clips.append(Clip(pick, gait, f"{folder.name}/{name}"))
    if command is None:
        words = ["python", "-m", "baselines.study", "gaits", "--db", str(db_path)]
        words += ["--gallery", str(folder)] + (["--robots", *robots] if robots else [])
        command = shlex.join(words)
    write_file(page, gallery_page(clips, integration, command, every, fps))
    return page
