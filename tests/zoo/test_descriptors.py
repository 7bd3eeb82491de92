"""Morphological descriptors: hand-worked values, ranges and purity."""

from __future__ import annotations

import numpy as np
import pytest

from modbot_gym.body import Body
from zoo import SUITE_DIR, load_suite
from zoo.descriptors import (
    DESCRIPTOR_NAMES,
    MAX_MODULES,
    descriptor_vector,
    descriptors,
    size,
)

SUITE = load_suite()


def test_names_are_the_eight_measures_in_a_fixed_order():
    assert DESCRIPTOR_NAMES == (
        "branching",
        "limbs",
        "length_of_limbs",
        "coverage",
        "joints",
        "proportion",
        "symmetry",
        "size",
    )
    assert tuple(descriptors(Body.parse("C[F:H0]"))) == DESCRIPTOR_NAMES


def test_lone_core():
    # m = 1: branching (m < 5), limbs (no leaf, l_max = 0), length of limbs and joints
    # (m < 3) are 0; the footprint is one cell: coverage 1/(1*1), proportion 1/1;
    # no cell lies off either mirror axis: symmetry 0; size 1/30.
    assert descriptors(Body.parse("C")) == pytest.approx(
        {
            "branching": 0.0,
            "limbs": 0.0,
            "length_of_limbs": 0.0,
            "coverage": 1.0,
            "joints": 0.0,
            "proportion": 1.0,
            "symmetry": 0.0,
            "size": 1 / 30,
        }
    )


def test_t_shape():
    # Core at (0,0), bricks at F (1,0), L (0,1), R (0,-1); m = 4.
    # branching: the core carries 3 (not 4) and m < 5 -> 0.
    # limbs: 3 leaves; m < 6 so l_max = m - 1 = 3 -> 3/3 = 1.
    # length of limbs: no module carries exactly one -> 0/(4-2) = 0.
    # footprint x in [0,1] (w = 2), y in [-1,1] (h = 3): coverage 4/6, proportion 2/3.
    # symmetry: x -> -x: only (1,0) is off the axis, (-1,0) is empty -> 0;
    #           y -> -y: (0,1) and (0,-1) mirror each other -> 2/2 = 1; max = 1.
    # size 4/30.
    assert descriptors(Body.parse("C[F:B0,L:B0,R:B0]")) == pytest.approx(
        {
            "branching": 0.0,
            "limbs": 1.0,
            "length_of_limbs": 0.0,
            "coverage": 4 / 6,
            "joints": 0.0,
            "proportion": 2 / 3,
            "symmetry": 1.0,
            "size": 4 / 30,
        }
    )


def test_snake():
    # The zoo's snake: C[L:H0-B0[F:H90-B-90[...[F:H90]]]]: 15 modules in a straight line
    # out of the core's left face (each H90-B-90 pair levels the brick again), cells
    # (0,1)..(0,15); m = 16, 8 hinges, the last H90 a leaf.
    # branching: the core carries 1 -> 0.
    # limbs: 1 leaf; l_max = 2*floor(10/3) + 10 mod 3 + 4 = 6 + 1 + 4 = 11 -> 1/11.
    # length of limbs: the 14 modules before the last carry one each -> 14/14 = 1.
    # footprint 1 x 16: coverage 16/16 = 1, proportion 1/16.
    # joints: 7 of the 8 hinges carry a module -> 7/14 = 0.5.
    # symmetry: no cell has x != 0; none of the 15 with y != 0 has its mirror -> 0.
    # size 16/30.
    assert SUITE["snake"] == (SUITE_DIR / "snake.txt").read_text().strip()
    assert descriptors(Body.parse(SUITE["snake"])) == pytest.approx(
        {
            "branching": 0.0,
            "limbs": 1 / 11,
            "length_of_limbs": 1.0,
            "coverage": 1.0,
            "joints": 0.5,
            "proportion": 1 / 16,
            "symmetry": 0.0,
            "size": 16 / 30,
        }
    )


def test_spider():
    # Four arms H90-B-90[F:H0-B0], one on each core face, each straight out to 4 cells;
    # m = 1 + 4*4 = 17, 8 hinges.
    # branching: the core carries 4, no brick carries 3 -> b = 1; floor(15/3) = 5 -> 1/5.
    # limbs: the 4 end bricks; l_max = 2*floor(11/3) + 11 mod 3 + 4 = 6 + 2 + 4 = 12 -> 4/12.
    # length of limbs: 3 per arm carry exactly one -> 12/15.
    # footprint 9 x 9: coverage 17/81, proportion 1.
    # joints: all 8 hinges carry a brick -> 8/15.
    # symmetry: x -> -x maps the front arm onto the back arm: 8/8 = 1 (y likewise).
    # size 17/30.
    assert descriptors(Body.parse(SUITE["spider"])) == pytest.approx(
        {
            "branching": 1 / 5,
            "limbs": 4 / 12,
            "length_of_limbs": 12 / 15,
            "coverage": 17 / 81,
            "joints": 8 / 15,
            "proportion": 1.0,
            "symmetry": 1.0,
            "size": 17 / 30,
        }
    )


def test_full_core_with_a_full_brick_reaches_branching_one():
    # m = 8: the core carries 4 and its front brick carries 3: b = 2, floor(6/3) = 2.
    # The 6 leaves reach l_max = 2*0 + 2 + 4 = 6 as well.
    d = descriptors(Body.parse("C[F:B0[F:H0,R:B0,L:B0],R:B0,Bk:B0,L:B0]"))
    assert d["branching"] == 1.0
    assert d["limbs"] == 1.0


def test_a_hinge_that_carries_nothing_is_not_a_joint():
    # m = 3: joints = (hinges carrying a module) / (m - 2).
    assert descriptors(Body.parse("C[F:H0,Bk:H0]"))["joints"] == 0.0
    assert descriptors(Body.parse("C[F:H0-B0]"))["joints"] == 1.0


def test_symmetry_ignores_module_kind_and_excludes_the_axis():
    # The hinge at (1,0) and the brick at (-1,0) mirror each other; (0,1) lies on the
    # x -> -x axis and is left out: 2/2. For y -> -y only (0,1) is off-axis, unmirrored.
    assert descriptors(Body.parse("C[F:H0,Bk:B0,L:B0]"))["symmetry"] == 1.0


def test_projection_counts_a_column_once():
    # A brick rolled 90 degrees turns its left face up: the hinge on it lies above the
    # brick, so the footprint is 2 cells, coverage 2/2 (not 3/2) and the body is 1 x 2.
    body = Body.parse("C[F:B90[L:H0]]")
    assert body.grid_cells()[("F", "L")][2] != 0
    d = descriptors(body)
    assert d["coverage"] == 1.0
    assert d["proportion"] == 0.5


@pytest.mark.parametrize("name", sorted(SUITE))
def test_every_suite_descriptor_lies_in_the_unit_interval(name):
    values = descriptor_vector(Body.parse(SUITE[name]))
    assert values.shape == (len(DESCRIPTOR_NAMES),)
    assert values.dtype == np.float64
    assert np.all((values >= 0.0) & (values <= 1.0)), dict(
        zip(DESCRIPTOR_NAMES, values, strict=True)
    )


def test_the_suite_is_spread_out_in_descriptor_space():
    vectors = np.array([descriptor_vector(Body.parse(s)) for s in SUITE.values()])
    assert len({tuple(v) for v in vectors}) == len(SUITE)


def test_descriptors_are_a_pure_function_of_the_body():
    a, b = Body.parse(SUITE["gecko"]), Body.parse(SUITE["spider"])
    first = descriptors(a)
    descriptors(b)
    assert descriptors(a) == first
    assert descriptors(Body.parse(SUITE["gecko"])) == first
    np.testing.assert_array_equal(descriptor_vector(a), list(first.values()))


def test_size_uses_max_modules_and_rejects_larger_bodies():
    body = Body.parse(SUITE["salamander"])  # 25 modules
    assert size(body) == 25 / MAX_MODULES
    assert descriptors(body, max_modules=50)["size"] == 0.5
    with pytest.raises(ValueError, match="more than max_modules"):
        descriptors(body, max_modules=20)


def test_markdown_table_lists_every_robot_with_its_values():
    from zoo import load_suite
    from zoo.descriptors import markdown_table

    suite = load_suite()
    lines = markdown_table(suite).splitlines()
    assert len(lines) == 2 + len(suite)
    gecko = next(line for line in lines if line.startswith("| gecko |"))
    values = [float(v) for v in gecko.strip("|").split("|")[1:]]
    np.testing.assert_allclose(values, descriptor_vector(Body.parse(suite["gecko"])), atol=5e-4)
