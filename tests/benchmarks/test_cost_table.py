"""The cost table times evaluations as a learner runs them."""

from benchmarks.cost_table import sine_gait, time_episode
from modbot_gym import SUITE_SPECS, ModBotEnv


def test_an_episode_that_diverges_stops_being_timed_at_its_divergence():
    # without the servo's armature linkin is flung off in its first control step at 1 ms
    env = ModBotEnv(SUITE_SPECS["linkin"], physics="paper", timestep=0.001)
    _, steps = time_episode(env, sine_gait(env.num_hinges))
    assert steps == 1


def test_an_episode_that_does_not_diverge_runs_every_action():
    env = ModBotEnv("C[F:H0-B0]", physics="paper", integrator="euler", timestep=0.002)
    _, steps = time_episode(env, sine_gait(env.num_hinges, steps=7))
    assert steps == 7
