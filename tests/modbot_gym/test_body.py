import json
import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from modbot_gym.body import MAX_DEPTH, MAX_MODULES, Body, BodySpecError, brick, core, hinge
from zoo import load_suite

SUITE = load_suite()
# Hinge counts of the paper's 20 robots.
HINGES = {
    "babya": 8, "babyb": 10, "blokky": 5, "garrix": 10, "gecko": 6, "insect": 9,
    "linkin": 12, "longleg": 12, "penguin": 12, "pentapod": 10, "queen": 9,
    "salamander": 14, "squarish": 6, "snake": 8, "spider": 8, "stingray": 9,
    "tinlicker": 8, "turtle": 13, "ww": 10, "zappa": 11,
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(SUITE))
def test_printing_a_parsed_suite_spec_gives_back_the_same_string(name):
    assert str(Body.parse(SUITE[name])) == SUITE[name]


@pytest.mark.parametrize("name", sorted(SUITE))
def test_dict_form_round_trips_through_json(name):
    body = Body.parse(SUITE[name])
    assert Body.from_dict(json.loads(json.dumps(body.to_dict()))) == body


def test_suite_has_the_twenty_robots_with_190_hinges():
    counts = {name: Body.parse(spec).num_hinges for name, spec in SUITE.items()}
    assert counts == HINGES
    assert sum(counts.values()) == 190


def test_spider_has_ten_neighbour_pairs_as_the_paper_says():
    spider = Body.parse(SUITE["spider"])
    pairs = spider.neighbour_pairs()
    assert len(pairs) == 10
    # Every pair of the four hip hinges meets through the core (distance 2) ...
    hips = [i for i, path in enumerate(spider.hinges) if len(path) == 1]
    assert all((a, b) in pairs for a in hips for b in hips if a < b)
    # ... and a hip and its knee meet through the brick between them.
    assert spider.tree_distance(("F",), ("F", "F", "F")) == 2


def test_tree_distance_counts_every_module_on_the_path():
    body = Body.parse("C[F:H0-B0[F:H0-H90]]")
    assert body.tree_distance((), ("F",)) == 1
    assert body.tree_distance(("F",), ("F", "F", "F", "F")) == 3
    assert body.tree_distance(("F", "F", "F"), ("F", "F", "F")) == 0


def test_hinge_order_does_not_depend_on_how_the_faces_were_written():
    a = Body.parse("C[L:H0,F:H90-B0[R:H0,F:H0]]")
    b = Body.parse("C[F:H90-B0[F:H0,R:H0],L:H0]")
    assert a == b
    assert a.hinges == (("F",), ("F", "F", "F"), ("F", "F", "R"), ("L",))


def test_grid_cells_follow_faces_and_rotations():
    body = Body.parse("C[F:B0,R:B0,Bk:B0,L:B90[L:B0]]")
    cells = body.grid_cells()
    assert cells[()] == (0, 0, 0)
    assert cells[("F",)] == (1, 0, 0)
    assert cells[("R",)] == (0, -1, 0)
    assert cells[("Bk",)] == (-1, 0, 0)
    assert cells[("L",)] == (0, 1, 0)
    # A brick rolled by 90 degrees about its outward axis (+y here) has its left face up.
    assert cells[("L", "L")] == (0, 1, 1)


def test_python_constructors_build_the_same_body_as_the_notation():
    built = Body(core(F=hinge(90, brick(-90, F=hinge(0, brick(0))))))
    assert built == Body.parse("C[F:H90-B-90[F:H0-B0]]")
    assert str(built) == "C[F:H90-B-90[F:H0-B0]]"


@pytest.mark.parametrize(
    ("spec", "message", "position"),
    [
        ("", "empty body spec", 0),
        ("C[F:H0-", "expected a module letter", 7),
        ("C[F:B0[", "expected a face", 7),
        ("C[F:B0", "expected ']'", 6),
        ("C[F:X0]", "expected a module letter (C, B or H), found 'X'", 4),
        ("B0", "must start with the core", 0),
        ("C[F:B0[Bk:H0]]", "a brick has no face 'Bk'", 7),
        ("C[Q:H0]", "expected a face (F, R, Bk or L), found 'Q'", 2),
        ("C[F:H0,L:B0,F:H90]", "face 'F' of this core is used twice", 12),
        ("C[F:H45]", "rotation must be 0, 90, -90 or 180 degrees, found '45'", 5),
        ("C[F:B-180]", "found '-180'", 5),
        ("C[F:H0-C]", "a core can only be the root", 7),
        ("C[F:H0[F:B0]]", "a hinge carries one module", 6),
        ("C[F:B0[L:B0[L:B0[L:B0]]]]", "two modules in grid cell (0, 0, 0)", 19),
        ("C[F:B0]]", "unexpected ']' after the end of the body", 7),
    ],
)
def test_invalid_specs_raise_one_error_type_naming_the_position(spec, message, position):
    with pytest.raises(BodySpecError, match=re.escape(message)) as caught:
        Body.parse(spec)
    assert caught.value.position == position
    assert f"at position {position}" in str(caught.value)
    assert isinstance(caught.value, ValueError)


@pytest.mark.parametrize(
    ("data", "message", "path"),
    [
        ({"module": "core", "children": {"F": {"module": "wheel"}}}, "unknown module", "C.F"),
        (
            {"module": "core", "children": {"F": {"module": "brick", "children": {"Bk": {}}}}},
            "a brick has no face 'Bk'",
            "C.F",
        ),
        (
            {"module": "core", "children": {"L": {"module": "hinge", "rotation": 45}}},
            "rotation 45",
            "C.L",
        ),
        ({"module": "brick"}, "root of a body must be a core", "C"),
        ({"module": "core", "colour": "red"}, "unknown keys", "C"),
    ],
)
def test_invalid_dicts_raise_naming_the_path_in_the_tree(data, message, path):
    with pytest.raises(BodySpecError, match=re.escape(message)) as caught:
        Body.from_dict(data)
    assert caught.value.path == path


def chain(n: int) -> str:
    """A core and ``n`` hinges in a line: depth n, n + 1 modules."""
    return "C[F:" + "-".join(["H0"] * n) + "]"


def bricks_nested(depth: int) -> str:
    return "C[F:" + "B0[F:" * (depth - 1) + "B0" + "]" * depth


@pytest.mark.parametrize(
    "spec",
    [bricks_nested(1000), chain(1000), "C[F:" + "B0[F:" * 5000],
    ids=["bricks", "hinges", "open"],
)
def test_a_spec_deeper_than_the_limit_is_a_body_spec_error_not_a_recursion_error(spec):
    with pytest.raises(BodySpecError, match=f"deeper than MAX_DEPTH = {MAX_DEPTH}"):
        Body.parse(spec)


def test_the_limits_hold_for_dicts_and_trees_built_in_code():
    deep = brick(0)
    for _ in range(3000):  # deeper than Python's recursion limit
        deep = brick(0, F=deep)
    with pytest.raises(BodySpecError, match="MAX_DEPTH"):
        Body(core(F=deep))
    data = {"module": "brick", "rotation": 0}
    for _ in range(3000):
        data = {"module": "brick", "rotation": 0, "children": {"F": data}}
    with pytest.raises(BodySpecError, match="MAX_DEPTH"):
        Body.from_dict({"module": "core", "children": {"F": data}})


def test_a_body_of_more_than_max_modules_is_refused():
    legs = ",".join(f"{face}:" + "-".join(["H0"] * 20) for face in ("F", "R", "Bk", "L"))
    with pytest.raises(BodySpecError, match=f"more than MAX_MODULES = {MAX_MODULES} modules"):
        Body.parse(f"C[{legs}]")  # 81 modules, none deeper than 20
    largest = "C[F:" + "-".join(["H0"] * 31) + ",Bk:" + "-".join(["H0"] * 32) + "]"
    assert len(Body.parse(largest).modules) == MAX_MODULES


@pytest.mark.parametrize(
    "data",
    [
        {"module": ["core"]},
        {"module": {"a": 1}},
        {"module": "core", 1: "x"},
        {"module": "core", "children": {None: {"module": "hinge"}}},
        {"module": "core", "children": {"F": {"module": "hinge", "rotation": [0]}}},
        {"module": "core", "children": []},
        ["core"],
    ],
)
def test_a_dict_of_the_wrong_types_is_a_body_spec_error_naming_the_path(data):
    with pytest.raises(BodySpecError, match=r"\(at C\)$|\(at C\.F\)$"):
        Body.from_dict(data)


def test_a_dict_sharing_one_subtree_between_faces_is_refused_at_once():
    shared = {"module": "brick", "rotation": 0}
    for _ in range(MAX_DEPTH - 1):  # 3 ** 31 modules to visit, were they all visited
        shared = {"module": "brick", "rotation": 0, "children": dict.fromkeys("FRL", shared)}
    with pytest.raises(BodySpecError, match=f"more than MAX_MODULES = {MAX_MODULES}"):
        Body.from_dict({"module": "core", "children": {"F": shared}})


# Values as json.load gives them, biased towards the words of the dict form, and keys
# that JSON cannot have (numbers, None) too.
WORDS = ["module", "rotation", "children", "core", "brick", "hinge", "F", "R", "Bk", "L"]
SCALARS = (
    st.sampled_from([*WORDS, 0, 90, -90, 180, 45, 90.0, True, None, ""])
    | st.integers()
    | st.floats()
    | st.text(max_size=4)
)
KEYS = st.sampled_from(WORDS) | st.text(max_size=3) | st.integers() | st.none()
JSON_VALUES = st.recursive(
    SCALARS,
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(KEYS, inner, max_size=4),
    max_leaves=40,
)
#: The profile's examples (tests/conftest.py: 200, or 10 000 with HYPOTHESIS_PROFILE=nightly).
FUZZ = settings(settings.default)


def parses_or_is_a_body_spec_error(data) -> None:
    try:
        body = Body.from_dict(data)
    except BodySpecError as exc:
        assert exc.path is not None and exc.path.startswith("C"), exc
    else:
        assert Body.from_dict(body.to_dict()) == body


@FUZZ
@given(JSON_VALUES)
def test_any_json_value_is_a_body_or_a_body_spec_error(data):
    parses_or_is_a_body_spec_error(data)


def positions(value, at=()):
    """The paths to every value inside ``value`` (dict keys and list indices)."""
    yield at
    if isinstance(value, dict | list):
        for key, item in value.items() if isinstance(value, dict) else enumerate(value):
            yield from positions(item, (*at, key))


@FUZZ
@given(st.sampled_from(sorted(SUITE)), st.data())
def test_a_suite_body_with_one_value_replaced_is_a_body_or_a_body_spec_error(name, data):
    tree = Body.parse(SUITE[name]).to_dict()
    where = data.draw(st.sampled_from(list(positions(tree))[1:]))
    value = data.draw(JSON_VALUES | st.sampled_from(WORDS))
    parent = tree
    for key in where[:-1]:
        parent = parent[key]
    parent[where[-1]] = value
    parses_or_is_a_body_spec_error(tree)
