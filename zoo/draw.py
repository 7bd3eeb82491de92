"""Draw a suite of bodies as one labelled contact-sheet PNG.

    python -m zoo.draw --out docs/zoo.png            # the paper's 20 robots
    python -m zoo.draw --suite DIR --out suite.png   # a generated suite

Each robot is rendered headless (MuJoCo's EGL or OSMesa back end) in its start pose,
from the same angle and distance, so that all are drawn at one scale, with a 20 cm bar
on the floor in front of each.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import mujoco  # zoo/__init__.py imports modbot_gym first: the OpenGL back end is picked
import numpy as np

from modbot_gym.body import Body
from modbot_gym.cli import ArgumentError, Parser, command, image_path
from modbot_gym.files import save_figure
from modbot_gym.model import build_spec
from zoo import SUITE_DIR, load_suite

#: Length of the bar drawn on the floor beside every robot, m.
SCALE_BAR = 0.2
#: The most columns of a sheet: 20 are 64 inches wide.
MAX_COLUMNS = 20
#: Camera distance per metre of a body's radius (the bounding sphere of its geoms).
FRAMING = 2.4


def _pose(body: Body | str) -> tuple[mujoco.MjSpec, np.ndarray, float]:
    """The body's spec, and the centre and radius of its geoms in the start pose, m."""
    spec = build_spec(body)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    robot = [g for g in range(model.ngeom) if model.geom_bodyid[g] > 0]
    centre = data.geom_xpos[robot].mean(axis=0)
    radius = float(np.max(np.linalg.norm(data.geom_xpos[robot] - centre, axis=1)) + 0.06)
    return spec, centre, radius


def render_body(
    body: Body | str,
    *,
    width: int = 400,
    height: int = 320,
    radius: float | None = None,
    scale_bar: float | None = SCALE_BAR,
) -> np.ndarray:
    """An RGB image (height, width, 3) of a body in its start pose.

    Args:
        body: the body or its one-line spec.
        width, height: image size, px.
        radius: frame a sphere of this radius, m, round the body's centre (the same for
            every body of a sheet puts them at one scale); None frames the body itself.
        scale_bar: length of a black bar on the floor in front of the body, m; None for
            none.
    """
    spec, centre, own = _pose(body)
    radius = own if radius is None else radius
    camera = mujoco.MjvCamera()
    camera.lookat[:] = centre
    camera.distance = FRAMING * radius
    camera.azimuth, camera.elevation = 135.0, -40.0
    if scale_bar is not None:
        # across the line of sight (azimuth 135 degrees), between the body and the camera
        toward_camera = np.array([np.sqrt(0.5), -np.sqrt(0.5), 0.0])
        bar = spec.worldbody.add_geom()
        bar.type = mujoco.mjtGeom.mjGEOM_BOX
        bar.size = [scale_bar / 2, 0.006, 0.001]
        bar.pos = [*(centre + (own + 0.03) * toward_camera)[:2], 0.001]
        bar.quat = [np.cos(np.pi / 8), 0.0, 0.0, np.sin(np.pi / 8)]  # 45 degrees about z
        bar.rgba = [0.05, 0.05, 0.05, 1.0]
        bar.contype = bar.conaffinity = 0
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    with mujoco.Renderer(model, height, width) as renderer:
        renderer.update_scene(data, camera=camera)
        return renderer.render()


def contact_sheet(specs: Mapping[str, str], out: str | Path, *, columns: int = 5) -> Path:
    """Render every body of ``specs`` (name -> spec) into one labelled PNG at ``out``.

    Every body is framed by the same sphere, the largest body's, so that all are drawn
    at one scale, each with a bar of :data:`SCALE_BAR` on the floor in front of it.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    bodies = {name: Body.parse(spec) for name, spec in specs.items()}
    radius = max(_pose(body)[2] for body in bodies.values())
    rows = math.ceil(len(specs) / columns)
    fig, axes = plt.subplots(rows, columns, figsize=(3.2 * columns, 2.8 * rows), squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for ax, (name, body) in zip(axes.ravel(), bodies.items()):
        ax.imshow(render_body(body, radius=radius))
        ax.set_title(
            f"{name}  ({body.num_hinges} hinges, {len(body.modules)} modules)", fontsize=10
        )
    fig.suptitle(
        f"all at one scale; the black bar in front of each robot is {100 * SCALE_BAR:.0f} cm",
        fontsize=11,
    )
    fig.tight_layout()
    out = save_figure(fig, out, dpi=100)
    plt.close(fig)
    return out


@command
def main(argv: list[str] | None = None) -> None:
    parser = Parser(prog="python -m zoo.draw", description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default=str(SUITE_DIR), help="folder of *.txt body specs")
    parser.add_argument("--out", default="zoo.png", help="PNG file to write")
    parser.add_argument("--columns", type=int, default=5)
    args = parser.parse_args(argv)
    if not 1 <= args.columns <= MAX_COLUMNS:
        parser.error(f"--columns must be in [1, {MAX_COLUMNS}], got {args.columns}")
    out = image_path("--out", args.out)
    try:
        specs = load_suite(args.suite)
    except (FileNotFoundError, ValueError) as exc:
        raise ArgumentError(f"--suite {args.suite}: {exc}") from None
    for name, spec in specs.items():  # every spec checked before any is drawn
        try:
            Body.parse(spec)
        except ValueError as exc:
            raise ArgumentError(f"--suite {args.suite}, {name}.txt: {exc}") from None
    try:
        path = contact_sheet(specs, out, columns=args.columns)
    except OSError as exc:
        raise ArgumentError(f"--out {out}: {exc.strerror or exc}") from None
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
