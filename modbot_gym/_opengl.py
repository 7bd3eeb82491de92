"""MuJoCo's OpenGL back end, chosen before anything of the project imports mujoco.

mujoco picks its back end once, when it is first imported. ``modbot_gym/__init__.py``
imports this module before any module that imports mujoco, and the other packages that
render (``baselines``, ``zoo``) import ``modbot_gym`` first in their ``__init__``, so this
runs in time: without a display, Linux renders headless through EGL. An explicit
``MUJOCO_GL`` (egl, osmesa, glfw) always wins.
"""

from __future__ import annotations

import os
import sys


def has_display() -> bool:
    """Whether a window can open: off Linux always assumed, on Linux ``DISPLAY`` or
    ``WAYLAND_DISPLAY`` set."""
    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


if "MUJOCO_GL" not in os.environ and not has_display():
    os.environ["MUJOCO_GL"] = "egl"
