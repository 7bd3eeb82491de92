"""The files of a generated suite: body specs, ``suite.csv``, ``evolution.csv``, ``suite.png``.

What each holds is in :mod:`zoo.generate`'s docstring; :func:`write_suite` writes a
chosen suite, :func:`evolution_log` the history of an evolution as it runs.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable, Sequence
from pathlib import Path

from modbot_gym.files import make_folder, write_file
from zoo.descriptors import DESCRIPTOR_NAMES
from zoo.evolution import EvolvedPopulation

__all__ = ["EVOLUTION_COLUMNS", "OUTPUTS", "evolution_log", "suite_names", "write_suite"]

#: The files of ``--out`` other than the bodies' specs.
OUTPUTS = ("evolution.csv", "suite.csv", "suite.png")
#: The columns of ``evolution.csv``, one row per generation.
EVOLUTION_COLUMNS = (
    "generation",
    "bodies_simulated",
    "best_speed_cm_s",
    "mean_speed_cm_s",
    "mean_novelty",
    "archive_size",
)


def suite_names(count: int) -> list[str]:
    """``gen000``, ``gen001``, ...: at least three digits, more if ``count`` needs them."""
    width = max(3, len(str(count - 1)))
    return [f"gen{i:0{width}d}" for i in range(count)]


def write_suite(
    out: str | Path, evolved: EvolvedPopulation, chosen: Sequence[int], *, sheet: bool = True
) -> dict[str, str]:
    """Write the bodies ``chosen`` (indices into ``evolved``) as a suite folder.

    Writes ``<name>.txt``, ``suite.csv`` and (``sheet=True``) ``suite.png`` into ``out``;
    returns name -> spec, in the order of ``chosen``.
    """
    out = make_folder(out)
    specs = {
        name: str(evolved.bodies[i])
        for name, i in zip(suite_names(len(chosen)), chosen, strict=True)
    }
    for name, spec in specs.items():
        write_file(out / f"{name}.txt", spec + "\n")
    table = io.StringIO(newline="")
    writer = csv.writer(table)
    writer.writerow(
        ["name", "speed_cm_s", "novelty", "modules", "hinges", *DESCRIPTOR_NAMES, "spec"]
    )
    for name, i in zip(specs, chosen, strict=True):
        body = evolved.bodies[i]
        writer.writerow(
            [
                name,
                f"{evolved.speeds[i]:.6f}",
                f"{evolved.novelty[i]:.6f}",
                len(body.modules),
                body.num_hinges,
                *(f"{v:.6f}" for v in evolved.descriptors[i]),
                str(body),
            ]
        )
    write_file(out / "suite.csv", table.getvalue())
    if sheet:
        from zoo.draw import contact_sheet  # renders with OpenGL: imported only when drawing

        contact_sheet(specs, out / "suite.png")
    return specs


def evolution_log(path: Path) -> Callable[[dict[str, float]], None]:
    """A ``log`` for :func:`evolve` that rewrites ``evolution.csv`` at ``path`` (whole,
    :func:`~modbot_gym.files.write_file`) with each row: a run ended early keeps every
    generation it finished."""
    table = io.StringIO(newline="")
    writer = csv.DictWriter(table, EVOLUTION_COLUMNS)
    writer.writeheader()

    def log(row: dict[str, float]) -> None:
        writer.writerow({key: f"{v:.6f}" if isinstance(v, float) else v for key, v in row.items()})
        write_file(path, table.getvalue())

    write_file(path, table.getvalue())
    return log
