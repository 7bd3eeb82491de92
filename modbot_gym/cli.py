"""What every command line of the project shares: bad input is one line and exit status 2.

A configuration is one frozen dataclass that checks itself (CleanRL's ``Args``): a bad
value raises :class:`FieldError`, a ``ValueError`` whose message names the field. Its
command line is derived from its fields: :func:`option` declares a field with its help
text (and flag, where it is not ``--field-name``), :func:`add_options` adds one argument
per such field to a :class:`Parser`, and :func:`from_args` turns the parsed namespace back
into the dataclass, a :class:`FieldError` into a one-line error that spells the field as
its flag. The helpers below give every command the same syntax for lists (``a,b`` or
``a b``), robots (``all``, any case, a close match suggested) and physics
(``--physics``/``--timestep``/``--integrator``, one argument group).

A command ends early by raising a :class:`CommandExit` (:class:`ArgumentError`, exit 2;
:class:`Interrupted`, 130 or 143), which prints nothing where it is made: its line is
printed once where the command exits, by :meth:`Parser.error` (argparse's exit) or by
the :func:`command` wrapper of its ``main``.

Why not tyro (CleanRL's choice), measured with tyro 1.0.17 on a ``TrainArgs``-like and a
study-like dataclass: its errors are panels of 6 to 14 lines (box-drawn even into a
file), one line only through ``tyro._errors.on_parse_error``, a hook its own docstring
calls private and liable to change in any release; a bad choice gets no close match
(``Expected one of ...``); a check of the dataclass fails as bare text, without the flag;
``-params`` exists only beside ``--params`` (``name="-params"`` spells ``---params``);
``--frameworks a,b`` is the one item ``'a,b'`` without a constructor of ours; and
``import tyro`` plus its first parse cost 0.24 s a start, against a whole ``--help`` of
0.57 to 0.87 s today. The benchmarks' 20 parsers and the site's command-line reference
read argparse parsers, so argparse would stay beside it: two layers instead of one.

The module is over 400 lines because it is that one layer, whole: every command's exits,
options, lists, robots, physics and paths, each used with the others.
"""

from __future__ import annotations

import argparse
import dataclasses
import difflib
import functools
import inspect
import math
import re
import signal
import sys
import threading
import types
import typing
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

__all__ = [
    "IMAGE_SUFFIXES",
    "ArgumentError",
    "CommandExit",
    "FieldError",
    "Interrupted",
    "ListAction",
    "NamesAction",
    "Parser",
    "Terminated",
    "accepted_names",
    "add_options",
    "add_physics",
    "add_robots",
    "check_physics",
    "choose",
    "choose_all",
    "command",
    "from_args",
    "image_path",
    "integer",
    "integrator_option",
    "key_values",
    "option",
    "output_path",
    "parse_integration",
    "physics_option",
    "signal_of",
    "sigterm_as_ctrl_c",
    "split_names",
    "timestep_option",
]

#: What an image written by a command may end in: formats matplotlib writes by itself.
IMAGE_SUFFIXES = frozenset({".png", ".pdf", ".svg", ".jpg", ".jpeg", ".eps", ".ps", ".tif"})


class CommandExit(SystemExit):
    """A command's end with one line on stderr, :attr:`line`: making it prints nothing,
    :meth:`report` prints it (:func:`command`, :meth:`Parser.error`)."""

    def __init__(self, line: str, status: int):
        self.line, self.reported = line, False
        super().__init__(status)

    def report(self) -> None:
        """Print :attr:`line` on stderr, unless this exit has printed it already."""
        if not self.reported:
            self.reported = True
            print(self.line, file=sys.stderr)


class ArgumentError(CommandExit):
    """A bad command line: ``<prog>: error: <message>`` and exit status 2."""

    def __init__(self, message: str, prog: str | None = None):
        super().__init__(f"{prog or _program()}: error: {message}", 2)


class Interrupted(CommandExit):
    """Ctrl-C or SIGTERM during a command's work: ``<prog>: <message>`` (saying what was
    kept) and the shell's exit status of the signal, 128 + its number (130 for SIGINT,
    143 for SIGTERM)."""

    def __init__(self, message: str, signum: signal.Signals, prog: str | None = None):
        super().__init__(f"{prog or _program()}: {message}", 128 + signum)


def command(main: Callable[..., Any]) -> Callable[..., Any]:
    """A command's ``main``, whose :class:`CommandExit` prints its line as it leaves
    (every command's is one: ``tests/test_command_lines.py``)."""

    @functools.wraps(main)
    def run(*args: Any, **kwargs: Any) -> Any:
        try:
            return main(*args, **kwargs)
        except CommandExit as end:
            end.report()
            raise

    return run


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the main thread was, so that it ends a command as Ctrl-C does."""


def signal_of(interrupt: KeyboardInterrupt) -> signal.Signals:
    """SIGTERM for a :class:`Terminated`, SIGINT for Ctrl-C's KeyboardInterrupt."""
    return signal.SIGTERM if isinstance(interrupt, Terminated) else signal.SIGINT


@contextmanager
def sigterm_as_ctrl_c() -> Iterator[None]:
    """Within it, SIGTERM raises :class:`Terminated` (a KeyboardInterrupt) in the main
    thread, so that ``except KeyboardInterrupt`` keeps what was finished for both.

    By default SIGTERM (``kill``, a batch system's or container's end of a job) ends
    Python at once, with nothing saved. Outside the main thread, where Python cannot
    set a handler, it changes nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def terminate(signum, frame):
        raise Terminated

    previous = signal.signal(signal.SIGTERM, terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _program() -> str:
    """The running command's short name: ``train`` for ``python -m baselines.train``."""
    spec = getattr(sys.modules["__main__"], "__spec__", None)
    name = spec.name.removesuffix(".__main__") if spec is not None else sys.argv[0]
    return name.rsplit(".", 1)[-1].rsplit("/", 1)[-1]


def _short(prog: str) -> str:
    """``study`` for a parser's prog ``python -m baselines.study run``."""
    words = prog.split()
    name = words[words.index("-m") + 1] if "-m" in words[:-1] else words[-1]
    return name.rsplit(".", 1)[-1].rsplit("/", 1)[-1]


class FieldError(ValueError):
    """A configuration field's bad value, in one line.

    The message names fields as ``{name}``: ``str(error)`` writes the name itself
    (``evaluations must be >= 1, got 0``), a command line its flag
    (``--evaluations must be >= 1, got 0``, :meth:`Parser.fail`).

    Attributes:
        fields: the fields the message names, the field at fault first.
    """

    def __init__(self, template: str, *fields: str):
        self.template, self.fields = template, fields
        super().__init__(self.spelled({}))

    def spelled(self, flags: Mapping[str, str]) -> str:
        """The message with each ``{field}`` written as ``flags[field]`` (or its name)."""
        return re.sub(
            r"\{(\w+)\}",
            lambda m: flags.get(m[1], m[1]) if m[1] in self.fields else m[0],
            self.template,
        )


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (not argparse's usage block)."""

    def error(self, message: str):
        """argparse's exit for a bad command line: the one line, then exit status 2."""
        end = ArgumentError(message, _short(self.prog))
        end.report()
        raise end

    def flags(self) -> dict[str, str]:
        """Each destination's flag: its longest option string (``-params``, ``--seed``)."""
        return {a.dest: max(a.option_strings, key=len) for a in self._actions if a.option_strings}

    def fail(self, error: FieldError) -> ArgumentError:
        """The one-line exit of a configuration's error, its fields spelled as flags (to
        raise: :func:`command` prints it)."""
        return ArgumentError(error.spelled(self.flags()), _short(self.prog))


# --------------------------------------------------------------- dataclass options
def option(
    default: Any = dataclasses.MISSING,
    *,
    help: str,
    factory: Callable[[], Any] | Any = dataclasses.MISSING,
    flag: str | None = None,
    metavar: str | None = None,
    choices: Iterable[str] | None = None,
    convert: Callable[[Any], Any] | None = None,
    group: str | None = None,
) -> Any:
    """A dataclass field that is also a command-line option.

    Args:
        default, factory: the field's default (or default factory); none makes the
            option required.
        help: the option's help text.
        flag: its spelling, when not ``--field-name``.
        metavar, choices: as argparse's.
        convert: turns what argparse parsed into the field's value (``key:value``
            strings into a dict); it raises :class:`FieldError`.
        group: the title of an argument group the option joins (``physics``).
    """
    metadata = {"help": help, "flag": flag, "metavar": metavar, "convert": convert}
    metadata |= {"choices": None if choices is None else list(choices), "group": group}
    return dataclasses.field(default=default, default_factory=factory, metadata=metadata)


def _options(cls: type) -> list[dataclasses.Field]:
    return [f for f in dataclasses.fields(cls) if "help" in f.metadata]


def _base(hint: Any) -> tuple[Any, bool]:
    """The type argparse parses an annotation's values as, and whether it takes several."""
    args = [a for a in typing.get_args(hint) if a is not type(None)]
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        hint = args[0]
        args = list(typing.get_args(hint))
    origin = typing.get_origin(hint) or hint
    if origin in (tuple, list):
        return (args[0] if args and args[0] is not Ellipsis else str), True
    if origin is dict:
        return str, True
    return hint, False


def add_options(parser: argparse.ArgumentParser, cls: type) -> None:
    """One argument per :func:`option` field of the dataclass ``cls``, in field order."""
    hints = typing.get_type_hints(cls)
    groups: dict[str, Any] = {}
    for f in _options(cls):
        meta = f.metadata
        target: Any = parser
        if meta["group"] is not None:
            if meta["group"] not in groups:
                groups[meta["group"]] = parser.add_argument_group(meta["group"])
            target = groups[meta["group"]]
        kind, several = _base(hints[f.name])
        kwargs: dict[str, Any] = {"dest": f.name, "help": meta["help"]}
        if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            kwargs["required"] = True
        else:
            default = f.default if f.default_factory is dataclasses.MISSING else f.default_factory()
            kwargs["default"] = list(default) if isinstance(default, tuple) else default
        if kind is bool:
            kwargs["action"] = "store_true"
        else:
            kwargs["type"] = kind
            if several:
                kwargs["nargs"] = "+"
            for key in ("metavar", "choices"):
                if meta[key] is not None:
                    kwargs[key] = meta[key]
        target.add_argument(meta["flag"] or "--" + f.name.replace("_", "-"), **kwargs)


def from_args(cls: type, args: argparse.Namespace, parser: Parser) -> Any:
    """The dataclass ``cls`` of a parsed command line; its :class:`FieldError` ends the
    command as a parse error does (:meth:`Parser.error`), its fields spelled as flags."""
    hints = typing.get_type_hints(cls)
    values = {}
    try:
        for f in _options(cls):
            value = getattr(args, f.name)
            if f.metadata["convert"] is not None and value is not None:
                value = f.metadata["convert"](value)
            elif isinstance(value, list) and _base(hints[f.name])[1]:
                value = tuple(value) if typing.get_origin(hints[f.name]) is tuple else value
            values[f.name] = value
        return cls(**values)
    except FieldError as error:
        message = error.spelled(parser.flags())
    parser.error(message)


def accepted_names(function: Callable) -> set[str] | None:
    """The keyword arguments ``function`` (or a class's ``__init__``) takes, following
    ``**kwargs`` up a class's bases; None where ``**kwargs`` takes anything."""
    owners = inspect.getmro(function) if inspect.isclass(function) else (function,)
    names: set[str] = set()
    for owner in owners:
        init = owner.__init__ if inspect.isclass(owner) else owner
        if inspect.isclass(owner) and "__init__" not in vars(owner):
            continue
        parameters = inspect.signature(init).parameters.values()
        names |= {p.name for p in parameters if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
        if not any(p.kind is p.VAR_KEYWORD for p in parameters):
            return names - {"self"}
        if owner is object or not inspect.isclass(function):
            return None
    return None


def integer(name: str, value: Any, low: int, high: float = math.inf) -> int:
    """``value`` if it is an int (not a bool) in ``[low, high)`` (said ``[low, high - 1]``).

    Raises:
        FieldError: of ``name``.
    """
    if isinstance(value, bool) or not isinstance(value, int):
        raise FieldError(f"{{{name}}} must be an integer, got {value!r}", name)
    if not low <= value < high:
        if high == 2**32:
            bound = f"in [{low}, 2**32)"
        else:
            bound = f"in [{low}, {high - 1}]" if high < math.inf else f">= {low}"
        raise FieldError(f"{{{name}}} must be {bound}, got {value}", name)
    return value


# ---------------------------------------------------------------------- lists, names
def split_names(values: str | Iterable[str]) -> list[str]:
    """Names given as ``a,b``, ``a b`` (several arguments) or both, in order."""
    items = [values] if isinstance(values, str) else values
    return [name.strip() for item in items for name in item.split(",") if name.strip()]


class ListAction(argparse.Action):
    """An ``nargs="+"`` option whose names may also be comma-separated: one flat list."""

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, split_names(values))


class NamesAction(argparse.Action):
    """Names of a fixed set (``names=``): ``a,b`` or ``a b``, ``all``, any case, a close
    match suggested for an unknown one; with ``nargs=None`` one name."""

    def __init__(self, option_strings, dest, names: Sequence[str], what: str, **kwargs):
        self.names, self.what = list(names), what
        super().__init__(option_strings, dest, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        try:
            if self.nargs is None:
                chosen: Any = choose(values, self.names, self.what)
            else:
                chosen = choose_all(values, self.names, self.what)
        except FieldError as error:
            parser.error(f"{option_string}: {error}")
        setattr(namespace, self.dest, chosen)


def add_robots(
    parser: argparse.ArgumentParser,
    flag: str = "--robots",
    default: str | Sequence[str] | None = None,
    help: str | None = None,
) -> None:
    """``--robots`` (several, default all) or ``--robot`` (one, ``default``) of
    :data:`modbot_gym.SUITE`, by :class:`NamesAction`."""
    from modbot_gym import SUITE

    several = default is None or not isinstance(default, str)
    parser.add_argument(
        flag,
        action=NamesAction,
        names=SUITE,
        what="robot",
        nargs="+" if several else None,
        default=list(SUITE) if default is None else default,
        metavar="ROBOT",
        help=help or ("a,b or a b, or all (default all)" if several else f"default {default}"),
    )


def choose(
    name: str, choices: Iterable[str], what: str = "robot", field: str = "", exact: bool = False
) -> str:
    """The one of ``choices`` that ``name`` means, in any case unless ``exact``; else a
    :class:`FieldError` (of ``field``) that suggests a close match and lists the choices."""
    choices = list(choices)
    if exact and name in choices:
        return name
    lookup = {c.lower(): c for c in choices}
    if not exact and isinstance(name, str) and name.lower() in lookup:
        return lookup[name.lower()]
    close = difflib.get_close_matches(str(name).lower(), lookup, n=1)
    hint = f"did you mean {lookup[close[0]]!r}? " if close else ""
    where = f"{{{field}}}: " if field else ""
    raise FieldError(
        f"{where}unknown {what} {name!r}; {hint}choose one of {', '.join(lookup.values())}",
        *([field] if field else []),
    )


def choose_all(
    names: str | Iterable[str], choices: Sequence[str], what: str = "robot", field: str = ""
) -> list[str]:
    """Each of ``names`` (``a,b``, a list, or ``all`` for every choice) by :func:`choose`;
    none repeated, at least one."""
    names = split_names(names)
    if names == ["all"]:
        return list(choices)
    chosen = [choose(name, choices, what, field) for name in names]
    where = f"{{{field}}}: " if field else ""
    if not chosen:
        raise FieldError(f"{where}give at least one {what}", *([field] if field else []))
    if len(set(chosen)) < len(chosen):
        twice = next(c for c in chosen if chosen.count(c) > 1)
        raise FieldError(f"{where}{what} {twice!r} is given twice", *([field] if field else []))
    return chosen


# --------------------------------------------------------------------------- physics
def physics_option(default: str | None = None) -> Any:
    """The ``--physics`` field: a preset of :data:`modbot_gym.physics.PHYSICS_PRESETS`."""
    from modbot_gym.physics import DEFAULT_PHYSICS, PHYSICS_PRESETS

    return option(
        DEFAULT_PHYSICS if default is None else default,
        help=f"the physics preset, one of {', '.join(PHYSICS_PRESETS)} (default %(default)s)",
        group="physics",
    )


def timestep_option() -> Any:
    """The ``--timestep`` field: None keeps the preset's."""
    return option(None, help="override the preset's time step, s", group="physics")


def integrator_option() -> Any:
    """The ``--integrator`` field: None keeps the preset's."""
    return option(
        None,
        help="override the preset's integrator (euler, rk4, implicitfast, ...)",
        group="physics",
    )


def add_physics(parser: argparse.ArgumentParser, default: str | None = None) -> None:
    """``--physics``, ``--timestep`` and ``--integrator`` as one argument group, for a
    command without a configuration dataclass; check them with :func:`check_physics`."""

    @dataclasses.dataclass(frozen=True)
    class _Physics:
        physics: str = physics_option(default)
        timestep: float | None = timestep_option()
        integrator: str | None = integrator_option()

    add_options(parser, _Physics)


def check_physics(physics: Any, timestep: Any = None, integrator: Any = None) -> Any:
    """The :class:`~modbot_gym.physics.Physics` of a preset and its overrides.

    Raises:
        FieldError: of ``physics``, ``timestep`` or ``integrator``, the one at fault.
    """
    from modbot_gym.physics import PHYSICS_PRESETS, resolve_physics

    if not isinstance(physics, str) or physics not in PHYSICS_PRESETS:
        raise FieldError(
            f"unknown {{physics}} {physics!r}; choose one of {', '.join(PHYSICS_PRESETS)}",
            "physics",
        )
    for name, value in (("integrator", integrator), ("timestep", timestep)):
        try:
            resolve_physics(physics, **{name: value})
        except (TypeError, ValueError) as exc:
            raise FieldError(str(exc).replace(name, f"{{{name}}}", 1), name) from None
    return resolve_physics(physics, timestep=timestep, integrator=integrator)


def parse_integration(text: str) -> tuple[str, float, dict[str, str]]:
    """``integrator:timestep[:key=value,...]`` (a benchmark's candidate) as its parts.

    Raises:
        ValueError: not of that form, or a time step that is no number.
    """
    parts = text.split(":")
    if len(parts) not in (2, 3):
        raise ValueError(
            f"{text!r}: write integrator:timestep or integrator:timestep:key=value,..."
        )
    try:
        timestep = float(parts[1])
    except ValueError:
        raise ValueError(f"{text!r}: time step {parts[1]!r} is no number") from None
    return parts[0], timestep, key_values(parts[2], text) if len(parts) == 3 else {}


def key_values(text: str, where: str) -> dict[str, str]:
    """``key=value,...`` (a benchmark's setting's options) as a dict of strings.

    Raises:
        ValueError: an item that is not ``key=value``, naming ``where``.
    """
    out: dict[str, str] = {}
    for item in filter(None, text.split(",")):
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"{where!r}: options are key=value, got {item!r}")
        out[key] = value
    return out


# ---------------------------------------------------------------------------- paths
def image_path(flag: str, value: str | Path) -> Path:
    """``value`` as the path of an image to write, or one line naming ``flag``."""
    path = Path(value)
    if path.suffix.lower() not in IMAGE_SUFFIXES:
        shown = ", ".join(sorted(IMAGE_SUFFIXES))
        raise ArgumentError(f"{flag} {value} must end in one of {shown}")
    if path.is_dir():
        raise ArgumentError(f"{flag} {value} is a folder, not an image file")
    return output_path(flag, path)


def output_path(flag: str, value: str | Path) -> Path:
    """``value`` as the path of a file to write, checked before any work is done for it
    (:func:`modbot_gym.files.check_output`: no link or folder there, a folder it can be
    written in), or one line naming ``flag``."""
    from modbot_gym.files import check_output

    try:
        return check_output(value)
    except OSError as exc:
        raise ArgumentError(f"{flag}: {exc}") from None
