"""The robot zoo: tools to make new suites of bodies, and the paper's 20 through them.

The paper's 20 bodies are package data of :mod:`modbot_gym` (``modbot_gym/bodies``);
this package re-exports their folder and loader (:data:`SUITE_DIR`,
:func:`load_suite`), and holds the tools built on them: ``zoo.descriptors`` (the
morphological descriptors), ``zoo.variation`` (random bodies, mutation, crossover),
``zoo.generate`` (a new suite: the command line, over ``zoo.generator_settings``,
``zoo.evolution`` and ``zoo.suite_files``) and ``zoo.draw`` (the contact sheet). It is
the top layer: ``modbot_gym`` <- ``baselines`` <- ``zoo``; the generator's speed test
uses the baselines' CPG controller and batched evaluator.
"""

from __future__ import annotations

# modbot_gym first: it picks MuJoCo's headless OpenGL back end before zoo.draw loads mujoco.
from modbot_gym.suites import MAX_SPEC_BYTES, SUITE_DIR, load_suite

__all__ = ["MAX_SPEC_BYTES", "SUITE_DIR", "load_suite"]
