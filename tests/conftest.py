"""Test set-up: the project's headless OpenGL choice comes before any test module imports
mujoco (a module that does ``import mujoco`` before ``import modbot_gym`` would otherwise
fix the back end first, as it would in a user's script).

The property-based tests (Hypothesis) run under a profile: ``default``, the same examples
on every run and few enough to keep the test command quick, or ``nightly``, 50 times as
many, drawn afresh each run::

    HYPOTHESIS_PROFILE=nightly python -m pytest tests/test_fuzzing.py tests/modbot_gym/test_body.py
"""

import os

from hypothesis import settings

import zoo  # noqa: F401

settings.register_profile("default", max_examples=200, deadline=None, derandomize=True)
settings.register_profile("nightly", max_examples=10_000, deadline=None, derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))
