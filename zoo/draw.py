"""Draw a suite of bodies as one labelled contact-sheet PNG.

    python -m zoo.draw --out docs/zoo.png            # the paper's 20 robots
    python -m zoo.draw --suite DIR --out suite.png   # a generated suite

Each robot is rendered headless (MuJoCo's EGL or OSMesa back end) in its start pose,
from the same angle, framed by its own size.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import mujoco
import numpy as np

import modbot_gym  # noqa: F401  (chooses a headless OpenGL back end before mujoco loads)
from modbot_gym.body import Body
from modbot_gym.cli import ArgumentError, Parser, image_path
from modbot_gym.model import build_model
from zoo import SUITE_DIR, load_suite


def render_body(body: Body | str, *, width: int = 400, height: int = 320) -> np.ndarray:
    """An RGB image (height, width, 3) of a body in its start pose."""
    model = build_model(body)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    robot = [g for g in range(model.ngeom) if model.geom_bodyid[g] > 0]
    centre = data.geom_xpos[robot].mean(axis=0)
    radius = np.max(np.linalg.norm(data.geom_xpos[robot] - centre, axis=1)) + 0.06
    camera = mujoco.MjvCamera()
    camera.lookat[:] = centre
    camera.distance = 3.2 * radius
    camera.azimuth, camera.elevation = 135.0, -40.0
    with mujoco.Renderer(model, height, width) as renderer:
        renderer.update_scene(data, camera=camera)
        return renderer.render()


def contact_sheet(specs: Mapping[str, str], out: str | Path, *, columns: int = 5) -> Path:
    """Render every body of ``specs`` (name -> spec) into one labelled PNG at ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = math.ceil(len(specs) / columns)
    fig, axes = plt.subplots(rows, columns, figsize=(3.2 * columns, 2.8 * rows), squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for ax, (name, spec) in zip(axes.ravel(), specs.items()):
        body = Body.parse(spec)
        ax.imshow(render_body(body))
        ax.set_title(
            f"{name}  ({body.num_hinges} hinges, {len(body.modules)} modules)", fontsize=10
        )
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out


def main(argv: list[str] | None = None) -> None:
    parser = Parser(prog="python -m zoo.draw", description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default=str(SUITE_DIR), help="folder of *.txt body specs")
    parser.add_argument("--out", default="zoo.png", help="PNG file to write")
    parser.add_argument("--columns", type=int, default=5)
    args = parser.parse_args(argv)
    if args.columns < 1:
        parser.error(f"--columns must be >= 1, got {args.columns}")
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
