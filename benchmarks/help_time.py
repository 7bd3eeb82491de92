"""How long each command takes to print its ``--help``, and what it imports to do so.

    python -m benchmarks.help_time                 # the five commands, 3 runs each
    python -m benchmarks.help_time --repeats 5 baselines.train

Each command runs as ``python -X importtime -m <command> --help`` in a fresh process,
``repeats`` times; prints the median wall time, the median CPU time the process used
(user + system: on a machine shared with other jobs the wall time is mostly waiting,
the CPU time is what the command costs), and which heavy libraries its help imported
(torch, Stable-Baselines3, SciPy, matplotlib, pycma: none, since every command imports
them only where it runs). Prints the machine's load average beside them.

On the 2-core development machine, shared with other jobs (load average 5.5 to 7), the
four commands that imported torch to print their help took 5.6 to 6.6 s of wall time and
4.1 to 4.4 s of CPU; importing it where it runs, 0.57 to 0.85 s and 0.44 to 0.53 s (zoo.draw,
which never did, 0.5 to 0.65 s).
"""

from __future__ import annotations

import re
import resource
import statistics
import subprocess
import sys
import time

from benchmarks._machine import machine_line
from modbot_gym.cli import Parser, command

#: The commands whose help is timed.
COMMANDS = ("baselines.train", "baselines.enjoy", "baselines.study", "zoo.generate", "zoo.draw")
#: The libraries a ``--help`` has no need of.
HEAVY = ("torch", "stable_baselines3", "scipy", "matplotlib", "cma", "ray")


def time_help(command: str) -> tuple[float, float, list[str]]:
    """One ``--help`` of ``command``: wall s, CPU s (user + system) and the heavy
    libraries it imported."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", command, "--help"],
        capture_output=True,
        text=True,
        check=True,
    )
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    return wall, cpu, imported(done.stderr)


def imported(importtime: str) -> list[str]:
    """The libraries of :data:`HEAVY` named as top-level imports in ``-X importtime``
    output."""
    names = set(re.findall(r"^import time:.*\|\s+(\S+)$", importtime, re.M))
    return [name for name in HEAVY if name in names]


@command
def main(argv: list[str] | None = None) -> None:
    parser = Parser(prog="python -m benchmarks.help_time", description=__doc__.splitlines()[0])
    parser.add_argument("commands", nargs="*", default=list(COMMANDS), metavar="COMMAND")
    parser.add_argument("--repeats", type=int, default=3, help="runs per command (3)")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error(f"--repeats must be >= 1, got {args.repeats}")
    print(machine_line(), flush=True)
    print(f"{'command':<18} {'wall (s)':>9} {'CPU (s)':>8}  heavy imports")
    for module in args.commands:
        runs = [time_help(module) for _ in range(args.repeats)]
        wall = statistics.median(r[0] for r in runs)
        cpu = statistics.median(r[1] for r in runs)
        heavy = sorted({name for r in runs for name in r[2]})
        print(f"{module:<18} {wall:>9.2f} {cpu:>8.2f}  {', '.join(heavy) or 'none'}", flush=True)
    print(machine_line("at the end"))


if __name__ == "__main__":
    main()
