"""Reading and writing files so that a planted link or a FIFO cannot redirect or stall it.

Every file the project writes goes through :func:`write_file` (or, for a writer that
wants a file name, :func:`replacing`): the bytes go to a new file beside the target,
created exclusively, which is then renamed over it, so a reader (or a process killed
meanwhile) finds the whole file or the one before, and a symbolic link where the file
should be is refused rather than written through. :func:`append_file` opens a log that
grows row by row with ``O_NOFOLLOW``; :func:`make_folder` creates an output folder and
refuses a link in its place.

Every file the project reads from a folder it did not write itself (a run folder, a
suite) goes through :func:`open_regular`, :func:`read_file` or :func:`read_json`: only
a regular file is opened (a FIFO would block ``open``, a device never end), its size is
capped before a byte is read, and JSON is refused beyond a nesting depth.

Each refusal is a :class:`RefusedFileError` whose message is one line naming the path::

    write_file("out/report.md", "text")   # out/report.md -> ../victim: victim untouched
    # RefusedFileError: out/report.md is a symbolic link: not written through
"""

from __future__ import annotations

import json
import os
import secrets
import stat
from collections.abc import Callable, Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import Any, BinaryIO, TextIO

__all__ = [
    "MAX_JSON_BYTES",
    "MAX_JSON_DEPTH",
    "RefusedFileError",
    "append_file",
    "check_output",
    "json_depth",
    "loads_json",
    "make_folder",
    "open_regular",
    "read_file",
    "read_json",
    "refuse_link",
    "replacing",
    "save_figure",
    "write_file",
]

#: The largest JSON file read by default, bytes: a run's config.json is about 4 KiB.
MAX_JSON_BYTES = 1 << 20
#: The deepest nesting of lists and objects read from JSON: a run's config has 4.
MAX_JSON_DEPTH = 32
# O_NOFOLLOW and O_NONBLOCK are POSIX; elsewhere the lstat checks below stand alone.
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_NONBLOCK = getattr(os, "O_NONBLOCK", 0)


class RefusedFileError(OSError, ValueError):
    """A path the project will not write through or read: a symbolic link where an
    output goes, a folder no file can be written in, something other than a regular
    file where a file is read, a file larger than it should be. The message is one
    line naming the path."""


def refuse_link(path: str | Path) -> None:
    """Refuse a symbolic link at ``path`` (a dangling one too), as an output.

    Raises:
        RefusedFileError: naming it.
    """
    path = Path(path)
    if path.is_symlink():
        raise RefusedFileError(f"{path} is a symbolic link: not written through")


def check_output(path: str | Path) -> Path:
    """``path`` as a file that can be written, checked before any work is done for it.

    The path must not be a link or a folder, and a file must be creatable in its folder
    (or, where that does not exist yet, in the nearest folder above it that does): an
    empty file of a name of our own is made there and removed.

    Raises:
        RefusedFileError: an empty path, a link or a folder at ``path``, a file on its
            way, or a folder that cannot be written in.
    """
    if not str(path).strip():
        raise RefusedFileError(f"{str(path)!r} names no file")
    path = Path(path)
    refuse_link(path)
    if path.is_dir():
        raise RefusedFileError(f"{path} is a folder, not a file")
    folder = path.parent
    while not folder.exists() and not folder.is_symlink() and folder != folder.parent:
        folder = folder.parent  # the nearest folder that exists: make_folder creates the rest
    if not folder.is_dir():
        raise RefusedFileError(f"{path}: {folder} on its way is not a folder")
    probe = folder / f".{secrets.token_hex(4)}.probe"
    try:
        os.close(os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW, 0o600))
    except OSError as exc:
        raise RefusedFileError(f"{path}: cannot write in {folder} ({exc.strerror})") from None
    probe.unlink()
    return path


def make_folder(path: str | Path) -> Path:
    """Create the folder ``path`` (and those above it) unless it exists: for a folder the
    project names inside one given to it (``<log-dir>/revde_cpg``), where a link planted
    in its place would send every file written into it elsewhere.

    Raises:
        RefusedFileError: ``path`` is a symbolic link, or not a folder.
        OSError: it cannot be created.
    """
    path = Path(path)
    refuse_link(path)
    path.mkdir(parents=True, exist_ok=True)
    if path.is_symlink() or not path.is_dir():  # made a link meanwhile, or a file
        raise RefusedFileError(f"{path} is not a folder")
    return path


@contextmanager
def replacing(path: str | Path) -> Iterator[Path]:
    """A new empty file's path beside ``path``, with its suffix; renamed over ``path``
    when the block ends without an exception, removed when it raises.

    For writers that want a file name (ffmpeg); :func:`write_file` is the usual way.

    Raises:
        RefusedFileError: ``path`` is a symbolic link or a folder.
    """
    path = Path(path)
    refuse_link(path)
    if path.is_dir():
        raise RefusedFileError(f"{path} is a folder, not a file")
    path.parent.mkdir(parents=True, exist_ok=True)  # a folder the caller chose, or made
    while True:  # O_EXCL | O_NOFOLLOW: a name of our own, never an existing file or link
        partial = path.with_name(f".{secrets.token_hex(4)}.{path.name}")
        try:
            os.close(os.open(partial, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW, 0o666))
            break
        except FileExistsError:
            continue
    try:
        yield partial
        refuse_link(path)  # planted while it was written
        os.replace(partial, path)
    finally:
        with suppress(FileNotFoundError):
            partial.unlink()


def write_file(path: str | Path, content: bytes | str | Callable[[BinaryIO], Any]) -> Path:
    """Write ``content`` (bytes, UTF-8 text, or a function that writes to a binary
    file) as the file ``path``, whole or not at all; returns ``path``.

    Raises:
        RefusedFileError: ``path`` is a symbolic link or a folder.
        OSError: it cannot be written.
    """
    path = Path(path)
    with replacing(path) as partial:
        fd = os.open(partial, os.O_WRONLY | os.O_TRUNC | _NOFOLLOW)
        with os.fdopen(fd, "wb") as file:
            if callable(content):
                content(file)
            else:
                file.write(content.encode() if isinstance(content, str) else content)
    return path


def save_figure(figure: Any, path: str | Path, **kwargs: Any) -> Path:
    """``figure.savefig`` (matplotlib's) as :func:`write_file` writes, in the format of
    the path's suffix; ``kwargs`` go to ``savefig``.

    Raises:
        RefusedFileError: ``path`` is a symbolic link or a folder.
        OSError: it cannot be written.
    """
    path = Path(path)
    format_ = path.suffix.lstrip(".").lower() or None
    return write_file(path, lambda file: figure.savefig(file, format=format_, **kwargs))


def append_file(path: str | Path) -> TextIO:
    """``path`` opened to append text (created if absent), never through a link.

    Raises:
        RefusedFileError: ``path`` is a symbolic link or not a regular file.
        OSError: it cannot be opened.
    """
    path = Path(path)
    refuse_link(path)
    if path.exists() and not path.is_file():  # a FIFO, a device: never opened
        raise RefusedFileError(f"{path} is not a regular file")
    flags = os.O_WRONLY | os.O_APPEND | os.O_CREAT | _NOFOLLOW | _NONBLOCK
    try:
        fd = os.open(path, flags, 0o666)
    except OSError as exc:
        if path.is_symlink():  # planted since the check
            raise RefusedFileError(f"{path} is a symbolic link: not written through") from None
        raise exc from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise RefusedFileError(f"{path} is not a regular file")
    return os.fdopen(fd, "a", newline="", encoding="utf-8")


def open_regular(path: str | Path, limit: int) -> BinaryIO:
    """``path`` opened to read, if it is a regular file of at most ``limit`` bytes.

    Checked before it is opened (a FIFO would block ``open``) and again once open.

    Raises:
        RefusedFileError: not a regular file, or larger than ``limit``.
        OSError: it cannot be opened (FileNotFoundError where there is none).
    """
    path = Path(path)
    if not stat.S_ISREG(os.stat(path).st_mode):
        raise RefusedFileError(f"{path} is not a regular file")
    # O_NONBLOCK: should it turn into a FIFO after the check, opening does not hang.
    file = os.fdopen(os.open(path, os.O_RDONLY | _NONBLOCK), "rb")
    info = os.fstat(file.fileno())
    if not stat.S_ISREG(info.st_mode):
        file.close()
        raise RefusedFileError(f"{path} is not a regular file")
    if info.st_size > limit:
        file.close()
        raise RefusedFileError(f"{path} is too large ({info.st_size} bytes, more than {limit})")
    return file


def read_file(path: str | Path, limit: int) -> bytes:
    """The bytes of the regular file ``path``, at most ``limit`` (:func:`open_regular`)."""
    with open_regular(path, limit) as file:
        data = file.read(limit + 1)
    if len(data) > limit:  # grew since it was opened
        raise RefusedFileError(f"{path} is too large (more than {limit} bytes)")
    return data


def json_depth(value: Any) -> int:
    """How deep lists and objects nest in ``value`` (0 for a number), walked without
    recursion."""
    deepest, stack = 0, [(value, 1)]
    while stack:
        item, depth = stack.pop()
        children = item.values() if isinstance(item, dict) else item
        if isinstance(item, dict | list):
            deepest = max(deepest, depth)
            stack.extend((child, depth + 1) for child in children)
    return deepest


def loads_json(text: str | bytes, where: str, max_depth: int = MAX_JSON_DEPTH) -> Any:
    """JSON text, nesting at most ``max_depth`` deep.

    Raises:
        ValueError: not UTF-8 JSON, or nested deeper; the message names ``where``.
    """
    try:
        value = json.loads(text.decode("utf-8") if isinstance(text, bytes) else text)
    except RecursionError:
        raise ValueError(f"{where} nests deeper than {max_depth} levels: refused") from None
    except UnicodeDecodeError as exc:
        raise ValueError(f"{where} is not UTF-8 text ({exc})") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{where} is not JSON ({exc})") from None
    if json_depth(value) > max_depth:
        raise ValueError(f"{where} nests deeper than {max_depth} levels: refused")
    return value


def read_json(path: str | Path, limit: int = MAX_JSON_BYTES, max_depth: int = MAX_JSON_DEPTH):
    """The JSON value of the regular file ``path`` of at most ``limit`` bytes, nesting at
    most ``max_depth`` deep.

    Raises:
        RefusedFileError: not a regular file, or too large.
        OSError: it cannot be read.
        ValueError: not UTF-8 JSON, or nested too deep; the message names ``path``.
    """
    return loads_json(read_file(path, limit), str(path), max_depth)
