"""The robot zoo: the paper's 20 bodies as data files, and tools to make new suites.

Each body is one file ``bodies/<name>.txt`` holding its one-line spec
(:mod:`modbot_gym.body`). This package holds data and loaders only at import time
(and picks MuJoCo's headless OpenGL back end, below); ``zoo.draw`` (the contact sheet)
and the generator import the simulator themselves.
"""

from __future__ import annotations

import os
import re
import stat
import sys
from pathlib import Path

# mujoco picks its OpenGL back end once, when it is first imported. Every module of the
# project that renders is inside zoo or modbot_gym, and modbot_gym imports zoo first, so
# this runs before any of them imports mujoco: without a display, Linux renders headless
# through EGL. An explicit MUJOCO_GL (egl, osmesa, glfw) always wins.
if sys.platform.startswith("linux") and "MUJOCO_GL" not in os.environ:
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        os.environ["MUJOCO_GL"] = "egl"

__all__ = ["MAX_SPEC_BYTES", "SUITE_DIR", "load_suite"]

#: The folder of the paper's 20 body specifications, inside the installed package.
SUITE_DIR = Path(__file__).resolve().parent / "bodies"
#: The largest body spec file read, bytes: the largest body allowed
#: (:data:`modbot_gym.body.MAX_MODULES` modules, about 12 characters each) is under 4 KiB.
MAX_SPEC_BYTES = 64 * 1024
#: A robot's name: the file's name less ``.txt``; it becomes part of a Gymnasium id.
_NAME = re.compile(r"[A-Za-z0-9_]+")


def _read_spec(path: Path, folder: Path) -> str:
    """The text of one spec file, checked before it is opened, and read with a bound."""
    if not _NAME.fullmatch(path.stem):
        raise ValueError(f"{path!r}: a robot's name is letters, digits and '_' only")
    try:
        target = path.resolve(strict=True)
    except (OSError, RuntimeError) as exc:  # a dangling or looping link
        raise ValueError(f"{path}: cannot be resolved ({exc})") from None
    if path.is_symlink() and not target.is_relative_to(folder):
        raise ValueError(f"{path} is a link out of the suite folder (to {target})")
    mode = os.stat(target).st_mode  # stat, never open: a FIFO would block
    if not stat.S_ISREG(mode):
        raise ValueError(f"{path} is not a regular file")
    if os.stat(target).st_size > MAX_SPEC_BYTES:
        raise ValueError(f"{path} has more than {MAX_SPEC_BYTES} bytes: not a body spec")
    # O_NONBLOCK: should the file turn into a FIFO after the check, opening does not hang.
    fd = os.open(target, os.O_RDONLY | os.O_NONBLOCK)
    with os.fdopen(fd, "rb") as f:
        if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
            raise ValueError(f"{path} is not a regular file")
        data = f.read(MAX_SPEC_BYTES + 1)
    if len(data) > MAX_SPEC_BYTES:
        raise ValueError(f"{path} has more than {MAX_SPEC_BYTES} bytes: not a body spec")
    try:
        return data.decode("utf-8").strip()
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path} is not UTF-8 text ({exc})") from None


def load_suite(directory: str | Path = SUITE_DIR) -> dict[str, str]:
    """Name -> one-line body spec for every ``*.txt`` file of a suite folder, by name.

    Only regular files are read, each at most :data:`MAX_SPEC_BYTES`; a link is followed
    only to a file inside the folder; a FIFO or device is refused without being opened.

    Raises:
        FileNotFoundError: the folder does not exist or holds no ``*.txt`` file.
        ValueError: a ``*.txt`` entry that is not such a file, or whose name is not
            letters, digits and ``_``; the message names it. Nothing is returned then.
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise FileNotFoundError(f"no suite folder at {directory}")
    folder = directory.resolve()
    specs = {p.stem: _read_spec(p, folder) for p in sorted(directory.glob("*.txt"))}
    if not specs:
        raise FileNotFoundError(f"suite folder {directory} holds no *.txt body specs")
    return specs
