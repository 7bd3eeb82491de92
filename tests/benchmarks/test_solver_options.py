"""The solver-options benchmark times every option beside its base in one run."""

import pytest

from benchmarks import solver_options


def test_every_option_is_timed_beside_its_base():
    argv = ["--robots", "gecko", "--model", "fast", "--base", "implicitfast:0.004",
            "--options", "iterations=10", "self_collision=0",
            "--controllers", "2", "--seconds", "0.4", "--rounds", "1"]  # fmt: skip
    row = solver_options.main(argv)["gecko"]
    assert list(row) == [
        "implicitfast:0.004",
        "implicitfast:0.004:iterations=10",
        "implicitfast:0.004:self_collision=0",
    ]
    assert all(cell["seconds"] > 0 for cell in row.values())


def test_a_bad_option_is_one_line():
    with pytest.raises(SystemExit):
        solver_options.main(["--robots", "gecko", "--options", "iterations"])
