"""Property-based tests (Hypothesis) of what a user types: body strings, environment
arguments and command-line options. Each input is either taken (and then works) or
refused with the documented exception naming what is wrong, never anything else.

The number of examples is the profile's (tests/conftest.py): a few here, where each
example builds a MuJoCo model, so that the test command stays quick;
``HYPOTHESIS_PROFILE=nightly`` runs 50 times as many. The dict form of a body is fuzzed
in tests/modbot_gym/test_body.py.
"""

from __future__ import annotations

import io
import math
from contextlib import redirect_stderr

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from baselines import train
from modbot_gym import SUITE_SPECS
from modbot_gym.body import Body, BodySpecError
from modbot_gym.cli import from_args
from modbot_gym.env import ModBotEnv
from zoo.generate import GeneratorSettings
from zoo.generate import build_parser as generate_parser
from zoo.variation import random_body

#: The profile's examples, and an eighth of them where one builds a MuJoCo model.
EXAMPLES = settings.default.max_examples
FUZZ = settings(settings.default, max_examples=EXAMPLES)
FUZZ_MODELS = settings(settings.default, max_examples=max(10, EXAMPLES // 8))
#: Pieces of the one-line notation, and a few that are not of it.
PIECES = st.sampled_from([*"CBH[]:-,FRL0123", "Bk", "B0", "H1", "x", " ", "\n"])


def spec_text(max_size: int) -> st.SearchStrategy[str]:
    """Strings of up to ``max_size`` pieces of the notation."""
    return st.lists(PIECES, max_size=max_size).map("".join)


def _is_spec_error(exc: Exception) -> bool:
    return isinstance(exc, BodySpecError) and "\n" not in str(exc)


@FUZZ
@given(spec_text(40) | st.text(max_size=20))
def test_any_string_is_a_body_or_a_body_spec_error(text):
    try:
        body = Body.parse(text)
    except BodySpecError as exc:
        assert _is_spec_error(exc), exc
    else:
        assert Body.parse(str(body)) == body  # the round trip


@FUZZ
@given(st.sampled_from(sorted(SUITE_SPECS)), st.data())
def test_a_suite_spec_with_one_edit_is_a_body_or_a_body_spec_error(name, data):
    spec = SUITE_SPECS[name]
    at = data.draw(st.integers(0, len(spec)))
    cut = data.draw(st.integers(0, 3))
    text = spec[:at] + data.draw(spec_text(3)) + spec[at + cut :]
    try:
        body = Body.parse(text)
    except BodySpecError as exc:
        assert _is_spec_error(exc), exc
    else:
        assert Body.parse(str(body)) == body


@FUZZ_MODELS
@given(st.integers(0, 2**32 - 1), st.integers(2, 12))
def test_a_random_body_builds_and_steps(seed, modules):
    body = random_body(np.random.default_rng(seed), modules)
    assert Body.parse(str(body)) == body
    env = ModBotEnv(body, physics="fast")
    obs, _ = env.reset(seed=seed)
    obs, reward, *_ = env.step(env.action_space.sample())
    env.close()
    assert obs.shape == env.observation_space.shape and math.isfinite(reward)


#: Values of any type a keyword argument may be given by mistake, and plausible ones.
ANY_VALUE = (
    st.floats()
    | st.floats(0.0, 10.0)
    | st.integers(-(10**20), 10**20)
    | st.sampled_from([None, True, False, "5", "far", [1, 2, 3], {"distance": "far"}, -1, 0])
)
ENV_ARGUMENTS = [
    "timestep",
    "integrator",
    "control_frequency",
    "kp",
    "kv",
    "damping",
    "armature",
    "torque_limit",
    "stiffness",
    "root_stiffness",
    "root_damping",
    "core_density",
    "self_collision",
    "reset_noise_scale",
    "width",
    "height",
    "camera_id",
    "default_camera_config",
]


@FUZZ_MODELS
@given(st.dictionaries(st.sampled_from(ENV_ARGUMENTS), ANY_VALUE, min_size=1, max_size=3))
def test_environment_arguments_are_taken_or_refused_by_name(kwargs):
    try:
        env = ModBotEnv("C[F:H0-B0,Bk:H0-B0]", physics="fast", **kwargs)
    except (TypeError, ValueError) as exc:
        assert any(name in str(exc) for name in kwargs), exc
        return
    try:
        env.reset(seed=0)
        if env.frame_skip <= 2_000:  # a slow control rate is taken, and slow to step
            obs, *_ = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
            assert obs.shape == env.observation_space.shape
    finally:
        env.close()


#: ``-params`` keys of the learners, and values in RL Zoo's syntax, sensible or not.
PARAM_KEYS = st.sampled_from(
    ["f", "cr", "population_size", "bounds", "n_eval_episodes", "batched", "verbose",
     "device", "sigma0", "popsize", "policy_kwargs", "cma_options", "bogus"]
)  # fmt: skip
PARAM_VALUES = st.sampled_from(
    ["0.5", "1e999", "-1", "0", "3", "20", "100000000", "'x'", "None", "True", "(1,-1)",
     "(-1,1)", "('a','b')", "[1]", "dict()", "dict(hidden_width=-1)", "dict(integrator='x')",
     "dict(popsize=3)", "'cpu'", "'bogus'", "nan", "lin_3e-4", "{1: 2}", ""]
)  # fmt: skip


@FUZZ
@given(
    st.sampled_from(["revde", "cmaes"]),
    st.lists(st.tuples(PARAM_KEYS, PARAM_VALUES), max_size=3),
    st.sampled_from(["1", "150", "0", "-3", "100000000000000", "x"]),
)
def test_train_options_make_a_config_or_exit_2_in_one_line(algo, params, steps):
    argv = ["--algo", algo, "--physics", "fast", "--evaluations", "1"]
    argv += ["--max-episode-steps", steps]
    argv += ["-params", *(f"{key}:{value}" for key, value in params)] if params else []
    parser, err = train.build_parser(), io.StringIO()
    try:
        with redirect_stderr(err):
            config = from_args(train.TrainArgs, parser.parse_args(argv), parser).config()
    except SystemExit as exc:
        assert exc.code == 2
        assert len(err.getvalue().strip().splitlines()) == 1, err.getvalue()
    except train.FieldError as exc:
        assert "\n" not in str(exc)
    else:
        assert isinstance(config, train.TrainConfig)
        assert 1 <= config.max_episode_steps <= train.LONGEST_EPISODE


GENERATOR_FLAGS = st.sampled_from(
    ["--population", "--generations", "--select", "--offspring", "--random-cpgs",
     "--neighbours", "--archive-add", "--archive-size", "--max-modules", "--seed"]
)  # fmt: skip
NUMBERS = st.sampled_from(["0", "1", "2", "15", "-1", "100000000", "1e3", "x", "2.5"])


@FUZZ
@given(st.lists(st.tuples(GENERATOR_FLAGS, NUMBERS), max_size=4))
def test_generate_options_make_settings_or_exit_2_in_one_line(flags):
    argv = ["--out", "suite", *(item for pair in flags for item in pair)]
    parser, err = generate_parser(), io.StringIO()
    try:
        with redirect_stderr(err):
            made = from_args(GeneratorSettings, parser.parse_args(argv), parser)
    except SystemExit as exc:
        assert exc.code == 2
        assert len(err.getvalue().strip().splitlines()) == 1, err.getvalue()
    else:
        assert made.population <= 20_000 and made.offspring <= 20_000


def test_the_nightly_profile_draws_fifty_times_the_examples_afresh():
    default, nightly = settings.get_profile("default"), settings.get_profile("nightly")
    assert nightly.max_examples == 50 * default.max_examples
    assert default.derandomize and not nightly.derandomize
