"""The preset check compares the frameworks' order on each robot under two presets."""

import numpy as np
import pytest

from baselines.study.report import StudyData
from benchmarks import preset_study


def study(physics: str, finals: dict[tuple[str, str], list[float]]) -> StudyData:
    # best-so-far curves of 4 evaluations that end at the given final speeds
    curves = {key: np.outer(values, [0.25, 0.5, 0.75, 1.0]) for key, values in finals.items()}
    frameworks = sorted({f for f, _ in finals})
    robots = sorted({r for _, r in finals})
    return StudyData(frameworks, robots, [], 4, curves, {}, {"physics": physics}, [])


FAST = {("a", "gecko"): [3.0, 3.2, 3.1], ("b", "gecko"): [1.0, 1.1, 0.9],
        ("a", "spider"): [2.0, 2.1, 1.9], ("b", "spider"): [1.0, 1.2, 1.1]}  # fmt: skip


def test_the_check_passes_when_the_order_agrees_on_every_robot(monkeypatch, capsys):
    paper = {key: [v * 1.3 for v in values] for key, values in FAST.items()}
    studies = {"f": study("fast", FAST), "p": study("paper", paper)}
    monkeypatch.setattr(preset_study, "load", studies.__getitem__)
    assert preset_study.compare(["f", "p"])
    out = capsys.readouterr().out
    assert "order agrees on 2 of 2 robots" in out and "PASS" in out


def test_a_clear_flip_on_half_the_robots_fails(monkeypatch, capsys):
    paper = dict(FAST)
    paper["a", "spider"], paper["b", "spider"] = FAST["b", "spider"], FAST["a", "spider"]
    studies = {"f": study("fast", FAST), "p": study("paper", paper)}
    monkeypatch.setattr(preset_study, "load", studies.__getitem__)
    assert not preset_study.compare(["f", "p"])
    assert "intervals do NOT overlap" in capsys.readouterr().out


def test_the_ratio_interval_holds_the_ratio_of_means():
    rng = np.random.default_rng(0)
    ratio, low, high = preset_study.ratio_interval(np.array([2.0, 2.2, 1.8]), np.ones(3), rng)
    assert ratio == pytest.approx(2.0) and low <= ratio <= high
