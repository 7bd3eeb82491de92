"""The robot zoo: the paper's 20 bodies as data files, and tools to make new suites.

Each body is one file ``bodies/<name>.txt`` holding its one-line spec
(:mod:`modbot_gym.body`). This package holds data and loaders only at import time
(and picks MuJoCo's headless OpenGL back end, below); ``zoo.draw`` (the contact sheet)
and the generator import the simulator themselves.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

# mujoco picks its OpenGL back end once, when it is first imported. Every module of the
# project that renders is inside zoo or modbot_gym, and modbot_gym imports zoo first, so
# this runs before any of them imports mujoco: without a display, Linux renders headless
# through EGL. An explicit MUJOCO_GL (egl, osmesa, glfw) always wins.
if sys.platform.startswith("linux") and "MUJOCO_GL" not in os.environ:
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        os.environ["MUJOCO_GL"] = "egl"

__all__ = ["SUITE_DIR", "load_suite"]

#: The folder of the paper's 20 body specifications, inside the installed package.
SUITE_DIR = Path(__file__).resolve().parent / "bodies"


def load_suite(directory: str | Path = SUITE_DIR) -> dict[str, str]:
    """Name -> one-line body spec for every ``*.txt`` file of a suite folder, by name."""
    directory = Path(directory)
    if not directory.is_dir():
        raise FileNotFoundError(f"no suite folder at {directory}")
    specs = {p.stem: p.read_text().strip() for p in sorted(directory.glob("*.txt"))}
    if not specs:
        raise FileNotFoundError(f"suite folder {directory} holds no *.txt body specs")
    return specs
