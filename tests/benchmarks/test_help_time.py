"""The help-time benchmark reads which libraries a command imported from its importtime."""

from benchmarks.help_time import imported, main

IMPORTTIME = """\
import time: self [us] | cumulative | imported package
import time:       547 |       6567 |   scipy
import time:     31537 |     262433 |           scipy.linalg
import time:    116417 |    7313445 |       torch
import time:        20 |         20 |   torchvision_like
"""


def test_the_heavy_libraries_are_read_off_importtime():
    assert imported(IMPORTTIME) == ["torch", "scipy"]
    assert imported("import time:        20 |         20 | numpy\n") == []


def test_a_run_prints_a_row_per_command_without_heavy_imports(capsys):
    main(["--repeats", "1", "zoo.draw"])
    load, header, row, end = capsys.readouterr().out.splitlines()
    assert " UTC, " in load and "load average " in load and load.endswith("at the start")
    assert header.split()[:1] == ["command"] and end.endswith("at the end")
    assert row.split()[0] == "zoo.draw" and row.endswith("  none")
