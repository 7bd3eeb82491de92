"""Test set-up: the project's headless OpenGL choice comes before any test module imports
mujoco (a module that does ``import mujoco`` before ``import modbot_gym`` would otherwise
fix the back end first, as it would in a user's script)."""

import zoo  # noqa: F401
