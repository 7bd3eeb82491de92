"""The report's figures: each framework in its colour, labels that read level, no point
cut by an axis, every mark explained, every point of a fit named."""

import numpy as np
import pytest
from matplotlib.colors import to_rgb
from matplotlib.patches import PathPatch

from baselines.frameworks import FRAMEWORKS
from baselines.study import stats
from baselines.study.data import StudyData
from baselines.study.report import figures, numbers

NAMES = ["cpg-revde", "ann-revde", "drl-ppo"]
ROBOTS = ["gecko", "snake", "spider"]


@pytest.fixture
def data():
    """A study of 3 frameworks, 3 robots and 4 repetitions of 20 evaluations, the CPG
    slowest everywhere: a framework ahead of another on every robot puts P(X > Y) at 1."""
    rng = np.random.default_rng(0)
    scale = {"cpg-revde": 1.0, "ann-revde": 10.0, "drl-ppo": 12.0}
    curves = {
        (f, r): stats.best_so_far(scale[f] + rng.random((4, 20))) for f in NAMES for r in ROBOTS
    }
    params = {
        (f, r): 10 * (k + 1) * (j + 1) for j, f in enumerate(NAMES) for k, r in enumerate(ROBOTS)
    }
    return StudyData(NAMES, ROBOTS, [], 20, curves, params, {"episode_seconds": 30.0}, [])


def test_the_boxplots_are_in_each_frameworks_colour_with_level_labels(data):
    for ax in figures.boxplots(numbers.at_checkpoints(data)).axes:
        boxes = [p for p in ax.patches if isinstance(p, PathPatch)]
        assert [to_rgb(b.get_facecolor()) for b in boxes] == [
            to_rgb(FRAMEWORKS[f].colour) for f in NAMES
        ]
        labels = ax.get_xticklabels()
        assert [t.get_text() for t in labels] == [FRAMEWORKS[f].label for f in NAMES]
        assert all(t.get_rotation() == 0 and t.get_fontsize() >= 10 for t in labels)


def test_points_at_0_and_1_are_drawn_whole(data):
    iqm, poi = figures.aggregate(*numbers.aggregate(data, n_boot=50, seed=0)).axes
    for ax in (iqm, poi):
        low, high = ax.get_xlim()
        assert low < 0 and high > 1
    ends = [line.get_xdata()[0] for line in poi.lines if len(line.get_xdata()) == 1]
    assert 0.0 in ends and 1.0 in ends  # the CPG behind every other on every robot


def test_the_reaches_marks_are_explained_in_the_legend(data):
    (ax,) = figures.best_so_far(data, numbers.aggregate_curves(data)).axes
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert texts[:3] == [FRAMEWORKS[f].label for f in NAMES]
    assert texts[3].startswith("evaluations DRL+PPO needs to reach") and len(texts) == 4


def test_the_regressions_points_are_named_and_its_fit_given(data):
    for ax, f in zip(figures.params_vs_fitness(data, numbers.fits(data)).axes, NAMES):
        assert sorted(t.get_text() for t in ax.texts) == sorted(ROBOTS)
        assert ax.get_title().startswith(f"{FRAMEWORKS[f].label}\nred line: r = ")
