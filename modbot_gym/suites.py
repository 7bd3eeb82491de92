"""Suites of bodies: the paper's 20 as package data, folders of specs, their registration.

A suite is a folder of ``<name>.txt`` files, each one body's one-line spec
(:mod:`modbot_gym.body`). The paper's 20 ship inside this package (:data:`SUITE_DIR`, as
Gymnasium ships its assets); :func:`load_suite` reads any such folder, and
:func:`register_suite` registers one (a generated suite, see :mod:`zoo.generate`) with
Gymnasium::

    ids = modbot_gym.register_suite("suites/s0")          # ["Suite-Gen000-v0", ...]
    env = gymnasium.make(ids[0])

Every ``<name>.txt`` of the folder becomes ``<prefix>-<Name>-v0``, ``Name`` capitalised
as :func:`modbot_gym.env_id` does, with the same entry points (``gym.make_vec`` gives
:class:`~modbot_gym.vector.ModBotVectorEnv`) and the same 150-step truncation as the
paper's 20 robots.
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path

from gymnasium.envs.registration import register, registry

import modbot_gym
from modbot_gym.body import Body, BodySpecError

__all__ = ["MAX_SPEC_BYTES", "SUITE_DIR", "load_suite", "register_suite"]

#: The folder of the paper's 20 body specifications, inside the installed package.
SUITE_DIR = Path(__file__).resolve().parent / "bodies"
#: The largest body spec file read, bytes: the largest body allowed
#: (:data:`modbot_gym.body.MAX_MODULES` modules, about 12 characters each) is under 4 KiB.
MAX_SPEC_BYTES = 64 * 1024
#: A robot's name: the file's name less ``.txt``; it becomes part of a Gymnasium id.
_NAME = re.compile(r"[A-Za-z0-9_]+")
_ENTRY_POINT = "modbot_gym.env:ModBotEnv"
_PREFIX = re.compile(r"[A-Za-z0-9_]+")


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


def _registered_body(env_id: str) -> str | None:
    """The spec a registered ModBot id was made with (normalised), or None if unregistered.

    Raises:
        ValueError: if the id is registered for something other than one ModBot body.
    """
    if env_id not in registry:
        return None
    spec = registry[env_id]
    body = spec.kwargs.get("body")
    if spec.entry_point != _ENTRY_POINT or body is None:
        raise ValueError(
            f"{env_id} is already registered for {spec.entry_point}; use another prefix"
        )
    return str(body) if isinstance(body, Body) else str(Body.parse(body))


def register_suite(directory: str | Path, prefix: str = "Suite") -> list[str]:
    """Register every body spec of a suite folder; returns the ids, by file name.

    Registering an id again with the same body is a no-op, so calling this twice on one
    folder is safe; an id already registered with another body (another folder under the
    same prefix, or two names that capitalise alike) is an error, and then nothing of
    this call is registered. ``register_suite(SUITE_DIR, prefix="ModBot")`` names the
    ids that ``import modbot_gym`` has already registered.

    Args:
        directory: a folder of ``<name>.txt`` files, one one-line body spec each.
        prefix: the first part of every id: letters, digits and ``_``.

    Raises:
        FileNotFoundError: if the folder does not exist or holds no ``*.txt`` spec.
        ValueError: for a bad prefix, an invalid spec (:class:`BodySpecError`, naming the
            file), a file that is not a regular file of at most 64 KiB inside the folder
            or whose name is not letters, digits and ``_`` (see :func:`load_suite`),
            or an id already registered with another body.
    """
    if not isinstance(prefix, str) or not _PREFIX.fullmatch(prefix):
        raise ValueError(f"prefix must be letters, digits and '_', not {prefix!r}")
    wanted: dict[str, str] = {}
    for name, spec in load_suite(directory).items():
        try:
            spec = str(Body.parse(spec))
        except BodySpecError as exc:
            raise BodySpecError(f"{Path(directory) / name}.txt: {exc}") from None
        env_id = modbot_gym.env_id(name, prefix)
        earlier = wanted.get(env_id, _registered_body(env_id))
        if earlier is not None and earlier != spec:
            raise ValueError(
                f"{env_id} is already registered with body {earlier}, not {spec}; "
                "use another prefix"
            )
        wanted[env_id] = spec
    added: list[str] = []
    try:
        for env_id, spec in wanted.items():
            if env_id not in registry:
                register(
                    id=env_id,
                    entry_point=_ENTRY_POINT,
                    vector_entry_point=modbot_gym.VECTOR_ENTRY_POINT,
                    # Read here, not at import: modbot_gym/__init__ imports this module.
                    max_episode_steps=modbot_gym.MAX_EPISODE_STEPS,
                    kwargs={"body": spec},
                )
                added.append(env_id)
    except Exception as exc:  # all or nothing: undo this call's registrations
        for env_id in added:
            del registry[env_id]
        raise ValueError(f"{directory}: cannot register {env_id}: {exc}") from None
    return list(wanted)
