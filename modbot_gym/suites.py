"""Register a folder of body specs (a generated suite, see :mod:`zoo.generate`) with Gymnasium.

    ids = modbot_gym.register_suite("suites/s0")          # ["Suite-Gen000-v0", ...]
    env = gymnasium.make(ids[0])

Every ``<name>.txt`` of the folder becomes ``<prefix>-<Name>-v0``, ``Name`` capitalised
as :func:`modbot_gym.env_id` does, with the same entry points (``gym.make_vec`` gives
:class:`~modbot_gym.vector.ModBotVectorEnv`) and the same 150-step truncation as the
paper's 20 robots.
"""

from __future__ import annotations

import re
from pathlib import Path

from gymnasium.envs.registration import register, registry

import modbot_gym
import zoo
from modbot_gym.body import Body, BodySpecError

__all__ = ["register_suite"]

_ENTRY_POINT = "modbot_gym.env:ModBotEnv"
_PREFIX = re.compile(r"[A-Za-z0-9_]+")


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
    this call is registered. ``register_suite(zoo.SUITE_DIR, prefix="ModBot")`` names the
    ids that ``import modbot_gym`` has already registered.

    Args:
        directory: a folder of ``<name>.txt`` files, one one-line body spec each.
        prefix: the first part of every id: letters, digits and ``_``.

    Raises:
        FileNotFoundError: if the folder does not exist or holds no ``*.txt`` spec.
        ValueError: for a bad prefix, an invalid spec (:class:`BodySpecError`, naming the
            file), a file that is not a regular file of at most 64 KiB inside the folder
            or whose name is not letters, digits and ``_`` (see :func:`zoo.load_suite`),
            or an id already registered with another body.
    """
    if not isinstance(prefix, str) or not _PREFIX.fullmatch(prefix):
        raise ValueError(f"prefix must be letters, digits and '_', not {prefix!r}")
    wanted: dict[str, str] = {}
    for name, spec in zoo.load_suite(directory).items():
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
