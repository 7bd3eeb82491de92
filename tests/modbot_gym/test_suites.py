"""register_suite: a folder of body specs becomes Gymnasium ids that gym.make builds."""

from __future__ import annotations

import os

import gymnasium as gym
import pytest

import modbot_gym
from modbot_gym import env_id
from modbot_gym.body import Body, BodySpecError
from modbot_gym.suites import register_suite

SPECS = {"walker": "C[F:H0-B0,Bk:H0-B0]", "tripod": "C[F:H90,R:H0-B0,L:H0-B0]"}


@pytest.fixture
def suite_dir(tmp_path):
    for name, spec in SPECS.items():
        (tmp_path / f"{name}.txt").write_text(spec + "\n")
    return tmp_path


def test_register_suite_makes_environments_whose_action_space_matches_the_body(suite_dir):
    ids = register_suite(suite_dir, prefix="TestSuite")
    assert ids == ["TestSuite-Tripod-v0", "TestSuite-Walker-v0"]
    for id_, name in zip(ids, sorted(SPECS)):
        env = gym.make(id_)
        try:
            assert env.spec.max_episode_steps == modbot_gym.MAX_EPISODE_STEPS
            assert env.unwrapped.body == Body.parse(SPECS[name])
            assert env.action_space.shape == (Body.parse(SPECS[name]).num_hinges,)
        finally:
            env.close()


def test_registering_the_same_folder_again_is_a_no_op(suite_dir):
    first = register_suite(suite_dir, prefix="TestAgain")
    assert register_suite(suite_dir, prefix="TestAgain") == first
    # The paper's suite under its own prefix names the ids import modbot_gym made.
    assert register_suite(modbot_gym.SUITE_DIR, prefix="ModBot") == [
        modbot_gym.env_id(name) for name in modbot_gym.SUITE
    ]


def test_another_body_under_a_registered_id_is_an_error_and_registers_nothing(tmp_path):
    (tmp_path / "a.txt").write_text("C[F:H0]")
    register_suite(tmp_path, prefix="TestClash")
    (tmp_path / "a.txt").write_text("C[Bk:H0]")
    (tmp_path / "b.txt").write_text("C[L:H0]")
    with pytest.raises(ValueError, match="TestClash-A-v0 is already registered"):
        register_suite(tmp_path, prefix="TestClash")
    assert "TestClash-B-v0" not in gym.registry
    assert env_id("a", "TestClash") == "TestClash-A-v0"


def test_a_folder_without_specs_or_a_bad_spec_or_prefix_is_refused(tmp_path):
    with pytest.raises(FileNotFoundError):
        register_suite(tmp_path)
    with pytest.raises(FileNotFoundError):
        register_suite(tmp_path / "missing")
    (tmp_path / "bad.txt").write_text("C[F:X0]")
    with pytest.raises(BodySpecError, match=r"bad\.txt"):
        register_suite(tmp_path, prefix="TestBad")
    with pytest.raises(ValueError, match="prefix"):
        register_suite(modbot_gym.SUITE_DIR, prefix="a/b")


def test_a_fifo_is_refused_without_being_opened(tmp_path):
    (tmp_path / "walker.txt").write_text(SPECS["walker"])
    os.mkfifo(tmp_path / "pipe.txt")  # opening it for reading would block forever
    with pytest.raises(ValueError, match=r"pipe\.txt is not a regular file"):
        modbot_gym.load_suite(tmp_path)


def test_links_out_of_the_folder_are_refused_and_links_inside_followed(tmp_path):
    suite = tmp_path / "suite"
    suite.mkdir()
    (suite / "walker.txt").write_text(SPECS["walker"])
    (suite / "again.txt").symlink_to(suite / "walker.txt")
    assert modbot_gym.load_suite(suite) == {"again": SPECS["walker"], "walker": SPECS["walker"]}
    (tmp_path / "outside.txt").write_text(SPECS["tripod"])
    (suite / "out.txt").symlink_to(tmp_path / "outside.txt")
    with pytest.raises(ValueError, match=r"out\.txt is a link out of the suite folder"):
        modbot_gym.load_suite(suite)
    (suite / "out.txt").unlink()
    (suite / "zero.txt").symlink_to("/dev/zero")
    with pytest.raises(ValueError, match=r"zero\.txt is a link out"):
        modbot_gym.load_suite(suite)


def test_a_file_larger_than_a_spec_is_refused_unread(tmp_path):
    (tmp_path / "huge.txt").write_text("C" * (modbot_gym.suites.MAX_SPEC_BYTES + 1))
    with pytest.raises(ValueError, match=r"huge\.txt has more than 65536 bytes"):
        modbot_gym.load_suite(tmp_path)


@pytest.mark.parametrize("name", ["two words", "new\nline", "dot.ted", "Ω"])
def test_names_that_cannot_be_an_id_are_refused_and_nothing_is_registered(tmp_path, name):
    (tmp_path / "aaa.txt").write_text(SPECS["walker"])
    (tmp_path / f"{name}.txt").write_text(SPECS["tripod"])
    with pytest.raises(ValueError, match="letters, digits and '_' only"):
        register_suite(tmp_path, prefix="TestNames")
    assert not [id_ for id_ in gym.registry if id_.startswith("TestNames")]
