"""The shared command-line helpers: a dataclass is its command line, one list syntax."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from modbot_gym import SUITE
from modbot_gym.cli import (
    ArgumentError,
    FieldError,
    Interrupted,
    Parser,
    add_options,
    check_physics,
    choose,
    choose_all,
    command,
    from_args,
    integer,
    option,
    parse_integration,
    physics_option,
    timestep_option,
)
from modbot_gym.model import DEFAULT_PHYSICS


@dataclass(frozen=True)
class Args:
    steps: int = option(3, help="steps")
    names: tuple[str, ...] = option(("a",), help="names")
    kwargs: dict = option(
        factory=dict,
        flag="-kw",
        convert=lambda items: dict(i.split(":") for i in items),
        help="k:v",
    )
    verbose: bool = option(False, help="say more")
    physics: str = physics_option()
    timestep: float | None = timestep_option()

    def __post_init__(self):
        integer("steps", self.steps, 1)
        check_physics(self.physics, self.timestep)


def parse(argv):
    parser = Parser(prog="python -m demo")
    add_options(parser, Args)
    return from_args(Args, parser.parse_args(argv), parser)


def test_a_dataclass_is_its_command_line():
    assert parse([]) == Args()
    args = parse(
        ["--steps", "5", "--names", "x", "y", "z", "-kw", "a:1", "--verbose", "--timestep", "0.004"]
    )
    assert args == Args(5, ("x", "y", "z"), {"a": "1"}, True, DEFAULT_PHYSICS, 0.004)


def test_a_field_error_names_the_field_in_the_library_and_the_flag_on_the_command_line(capsys):
    with pytest.raises(ValueError, match=r"^steps must be >= 1, got 0$"):
        Args(steps=0)
    with pytest.raises(SystemExit) as caught:
        parse(["--steps", "0"])
    assert caught.value.code == 2
    assert capsys.readouterr().err == "demo: error: --steps must be >= 1, got 0\n"
    with pytest.raises(SystemExit):
        parse(["--timestep", "-1"])
    assert capsys.readouterr().err.startswith("demo: error: --timestep must be in [1e-6, 0.2] s")


def test_an_exit_prints_nothing_when_made_and_its_line_once_where_the_command_ends(capsys):
    refusal = ArgumentError("--steps must be >= 1, got 0", "demo")
    Interrupted("interrupted: nothing kept", 15, "demo")
    assert capsys.readouterr().err == ""

    @command
    def inner(argv):
        raise refusal

    @command
    def outer(argv):
        return inner(argv)

    with pytest.raises(SystemExit) as caught:
        outer([])
    assert caught.value is refusal and caught.value.code == 2
    assert capsys.readouterr().err == "demo: error: --steps must be >= 1, got 0\n"


def test_names_take_commas_or_spaces_all_and_any_case_with_a_close_match_suggested():
    assert choose_all("spider,gecko", SUITE) == choose_all(["spider", "gecko"], SUITE)
    assert choose_all(["spider,gecko", "Snake"], SUITE) == ["spider", "gecko", "snake"]
    assert choose_all("all", SUITE) == list(SUITE)
    assert choose("GECKO", SUITE) == "gecko"
    with pytest.raises(FieldError, match="unknown robot 'gekko'; did you mean 'gecko'"):
        choose("gekko", SUITE)
    with pytest.raises(FieldError, match="given twice"):
        choose_all("spider,spider", SUITE)
    with pytest.raises(FieldError, match="unknown name 'F'"):
        choose("F", ["f"], "name", exact=True)
    with pytest.raises(FieldError) as caught:
        choose_all("x", SUITE, "robot", "robots")
    assert caught.value.spelled({"robots": "--robots"}).startswith("--robots: unknown robot 'x'")


def test_a_benchmarks_integration_is_parsed_in_one_place():
    assert parse_integration("rk4:0.0005") == ("rk4", 0.0005, {})
    assert parse_integration("implicitfast:0.004:iterations=20,cone=elliptic") == (
        "implicitfast", 0.004, {"iterations": "20", "cone": "elliptic"},
    )  # fmt: skip
    for bad in ("rk4", "rk4:x", "rk4:0.001:iterations"):
        with pytest.raises(ValueError, match=repr(bad)):
            parse_integration(bad)
