"""CMA-ES states: saved as plain data, resumed bit-identically, and the states saved
before they were plain data (pycma's object graph, by reflection) still load.

The committed states of then (``tests/data/cmaes_states_before_plain_data.zip``) were
made by the code of commit bc38a66: three small optimisers (full covariance; bounds,
selective mirrors, a generation cut short and an ask pending; a diagonal covariance),
each saved after some generations on the sphere, with the candidates and fitness that
the code of then gave next. ``tests/data/cmaes_run_before_plain_data/`` is the run
folder of ``python -m baselines.train --algo cmaes --policy cpg --evaluations 8
--max-episode-steps 5`` of then (config.json, model.zip, best_params.npy), with the
candidates the loaded model of then asked next (``expected_next_candidates.npy``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from baselines import enjoy
from baselines.archive import read_archive
from baselines.optimisers import CMAESOptimiser
from baselines.train import make_env

DATA = Path(__file__).resolve().parents[1] / "data"
OLD_STATES = DATA / "cmaes_states_before_plain_data.zip"
OLD_RUN = DATA / "cmaes_run_before_plain_data"


def sphere(candidates: np.ndarray) -> np.ndarray:
    return -np.sum(candidates**2, axis=1)


@pytest.mark.parametrize("name", ["full", "bounds_pending", "diagonal"])
def test_a_state_saved_before_plain_data_loads_and_resumes_as_then(name):
    case = read_archive(OLD_STATES)["cases"][name]
    dim = len(case["next_candidates"][0][0])
    optimiser = CMAESOptimiser(np.zeros(dim), 1.0, seed=0)  # its settings: the state's

    optimiser.load_state_dict(case["state"])
    if case["pending_candidates"] is not None:  # the ask pending when it was saved
        optimiser.tell(case["pending_candidates"], case["pending_fitness"])

    for expected, fitness in zip(case["next_candidates"], case["next_fitness"], strict=True):
        candidates = optimiser.ask()
        np.testing.assert_array_equal(candidates, expected)
        np.testing.assert_array_equal(sphere(candidates), fitness)
        optimiser.tell(candidates, fitness)


def test_a_run_folder_saved_before_plain_data_loads_resumes_and_replays(capsys):
    config = enjoy.read_config(OLD_RUN)
    model = enjoy.load_model(config, OLD_RUN, make_env(config))

    assert (model.optimiser.generation, model.optimiser.num_evaluations) == (1, 8)
    expected = np.load(OLD_RUN / "expected_next_candidates.npy")
    np.testing.assert_array_equal(model.optimiser.ask(), expected)
    assert enjoy.main(["--run", str(OLD_RUN)]) == pytest.approx(6.471262645794641)
