"""A MkDocs hook: the paper's study robot by robot, read from the report's own tables.

Where a page holds ``<!-- robot-results -->``, one section per robot of the suite replaces
it: the robot's body spec and, for each framework, its mean best speed in learning over
the study's runs (``docs/study/efficacy.csv``) and its learned controllers' replayed
speed (``docs/study/replays.csv``). Both files are what ``python -m baselines.study
report`` wrote, so the page shows the committed report's numbers and nothing else.
"""

from __future__ import annotations

import csv
import sys
from collections import defaultdict
from pathlib import Path
from statistics import mean

MARKER = "<!-- robot-results -->"
ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "docs" / "study"
BODIES = ROOT / "modbot_gym" / "bodies"
#: the replay that is the honest score: the study's own integration, 20 perturbed starts
HONEST = "euler:0.001"


def read(name: str) -> list[dict[str, str]]:
    with open(STUDY / name, newline="") as f:
        return list(csv.DictReader(f))


def results() -> str:
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))  # this clone's baselines, installed or not
    from baselines.frameworks import FRAMEWORKS

    efficacy = read("efficacy.csv")
    replayed: dict[tuple[str, str], list[float]] = defaultdict(list)
    for row in read("replays.csv"):
        value = row.get(f"{HONEST} replayed_cm_s", "")
        if value:
            replayed[row["robot"], row["framework"]].append(float(value))
    robots: dict[str, list[dict[str, str]]] = defaultdict(list)
    for row in efficacy:
        robots[row["robot"]].append(row)
    parts = []
    for robot, rows in sorted(robots.items()):
        spec = (BODIES / f"{robot}.txt").read_text().strip()
        parts.append(f"## {robot}\n")
        parts.append(f"`{spec}`: {spec.count('H')} hinges.\n")
        parts.append(
            "| framework | runs | best in learning, cm/s (mean ± SD) | replayed, cm/s "
            "(mean of the runs) | kept | controller parameters |\n|---|---:|---:|---:|---:|---:|"
        )
        for row in rows:
            label = FRAMEWORKS[row["framework"]].label
            best = f"{float(row['mean_cm_s']):.2f} ± {float(row['sd_cm_s']):.2f}"
            if row["best"] == "True":
                best = f"**{best}**"
            if row["significantly_best"] == "True":
                best += " †"
            runs = replayed.get((robot, row["framework"]), [])
            again = f"{mean(runs):.2f}" if runs else "—"
            kept = f"{100 * mean(runs) / float(row['mean_cm_s']):.0f}%" if runs else "—"
            parts.append(
                f"| {label} | {row['repetitions']} | {best} | {again} | {kept} | "
                f"{row['num_params']} |"
            )
        parts.append("")
    return "\n".join(parts)


def on_page_markdown(markdown: str, page, config, files) -> str:
    if MARKER not in markdown:
        return markdown
    return markdown.replace(MARKER, results())
