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

import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest

from baselines import enjoy
from baselines.archive import read_archive, write_archive
from baselines.optimisers import CMAESOptimiser
from baselines.optimisers.cmaes import STATE_VERSION
from baselines.train import make_env

DATA = Path(__file__).resolve().parents[1] / "data"
OLD_STATES = DATA / "cmaes_states_before_plain_data.zip"
OLD_RUN = DATA / "cmaes_run_before_plain_data"


def sphere(candidates: np.ndarray) -> np.ndarray:
    return -np.sum(candidates**2, axis=1)


#: name -> (dimension, optimiser settings, generations before the interruption, after)
SETUPS = {
    # an eigen decomposition every generation (CSA step size)
    "full": (10, {}, 6, 14),
    # pycma's selective mirrors (popsize < 6) and bounds (BoundTransform, maxstd); the
    # first tell after the resumption finds the last mirror the worst, and mirrors it not
    "bounds-mirrors": (4, {"popsize": 5, "bounds": (0.0, 1.0)}, 19, 14),
    "diagonal": (8, {"CMA_diagonal": True}, 5, 10),
    # diagonal decoding on a full covariance (its own path pc2)
    "diagonal-decoding": (10, {"CMA_diagonal_decoding": 1}, 6, 10),
    # dimension >= 300: TPA step size, its mean shift samples; a lazy eigen decomposition
    # (every 8.6 generations: after 9), saved in between, next made after the resumption
    "tpa-lazy": (300, {"popsize": 6}, 12, 10),
}


def make(name: str, seed: int = 5) -> CMAESOptimiser:
    dim, settings, _, _ = SETUPS[name]
    return CMAESOptimiser(np.full(dim, 0.5), 0.3, seed=seed, **settings)


def through_a_file(state: dict) -> dict:
    """The state as :func:`baselines.archive.read_archive` gives it back from a file."""
    with tempfile.TemporaryDirectory() as folder:
        write_archive(Path(folder) / "state.zip", state)
        return read_archive(Path(folder) / "state.zip")


def generations(optimiser: CMAESOptimiser, n: int, pending=None):
    """Asked candidates and told fitness of ``n`` generations; ``pending`` is told first."""
    asked, told = [], []
    for i in range(n):
        candidates = optimiser.ask() if i or pending is None else pending
        fitness = sphere(candidates)
        optimiser.tell(candidates, fitness)
        asked.append(candidates)
        told.append(fitness)
    return asked, told


@pytest.mark.parametrize("pending", [False, True], ids=["told", "ask-pending"])
@pytest.mark.parametrize("name", SETUPS)
def test_an_interrupted_run_resumes_bit_identically(name, pending):
    warnings.simplefilter("ignore")  # pycma's notes on its own consistency checks
    _, _, before, after = SETUPS[name]
    uninterrupted = make(name)
    generations(uninterrupted, before)
    sampler = uninterrupted._es.sm
    eigen_before = getattr(sampler, "count_eigen", 0)
    sigma_before = uninterrupted.sigma
    expected = generations(uninterrupted, after)

    interrupted = make(name)
    generations(interrupted, before)
    candidates = interrupted.ask() if pending else None
    state = through_a_file(interrupted.state_dict())
    resumed = make(name, seed=99)  # its own seed and distribution are replaced
    resumed.load_state_dict(state)
    got = generations(resumed, after, candidates)

    for a, b in zip(got[0] + got[1], expected[0] + expected[1], strict=True):
        np.testing.assert_array_equal(a, b)
    assert (resumed.generation, resumed.num_evaluations) == (
        uninterrupted.generation,
        uninterrupted.num_evaluations,
    )
    np.testing.assert_array_equal(resumed.mean, uninterrupted.mean)
    assert resumed.sigma != sigma_before  # the step size adapted after the resumption
    if name != "diagonal":  # and pycma decomposed its covariance again
        assert resumed._es.sm.count_eigen > eigen_before


def test_a_generation_cut_short_before_the_interruption_resumes_bit_identically():
    # told 2 of 9: pycma is not told, and its strategy is left as the ask made it
    def run() -> CMAESOptimiser:
        optimiser = CMAESOptimiser(np.full(6, 0.5), 0.3, seed=2)
        generations(optimiser, 4)
        candidates = optimiser.ask()
        optimiser.tell(candidates[:2], sphere(candidates[:2]))
        return optimiser

    uninterrupted = run()
    expected, _ = generations(uninterrupted, 10)
    resumed = CMAESOptimiser(np.full(6, 0.5), 0.3, seed=0)
    resumed.load_state_dict(through_a_file(run().state_dict()))
    got, _ = generations(resumed, 10)

    for a, b in zip(got, expected, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("name", ["full", "bounds-mirrors"])
def test_a_resumed_optimiser_gives_pycmas_mean_at_once(name):
    optimiser = make(name)
    generations(optimiser, 3)
    resumed = make(name)

    resumed.load_state_dict(optimiser.state_dict())

    np.testing.assert_array_equal(resumed.mean, optimiser._es.result.xfavorite)


def test_the_state_is_plain_data_of_pycmas_numbers():
    optimiser = make("full")
    generations(optimiser, 3)
    told = optimiser._es.sm.C.copy()
    optimiser.ask()  # decomposes C, made symmetric: the state is that of before
    state = optimiser.state_dict()

    def plain(value) -> bool:
        if isinstance(value, dict):
            return all(isinstance(k, str) and plain(v) for k, v in value.items())
        if isinstance(value, tuple | list):
            return all(plain(v) for v in value)
        return value is None or isinstance(value, np.ndarray | int | float | str)

    assert plain(state) and state["version"] == STATE_VERSION
    strategy = state["strategy"]
    np.testing.assert_array_equal(strategy["sampler"]["C"], told)
    assert strategy["countiter"] == 3 and state["pending"].shape == (optimiser.popsize, 10)


def test_a_state_whose_pending_candidates_do_not_come_again_is_refused():
    optimiser = make("full")
    generations(optimiser, 2)
    optimiser.ask()
    state = optimiser.state_dict()
    state["pending"] = state["pending"] + 1e-12

    with pytest.raises(ValueError, match="does not ask again the candidates"):
        make("full").load_state_dict(state)


def test_a_state_of_an_unknown_version_or_shape_is_refused():
    state = make("full").state_dict()
    with pytest.raises(ValueError, match="unknown CMA-ES state version 3"):
        make("full").load_state_dict(dict(state, version=3))
    strategy = dict(state["strategy"], pc=np.zeros(3))
    with pytest.raises(ValueError, match=r"does not fit cma.*pc"):
        make("full").load_state_dict(dict(state, strategy=strategy))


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
    assert optimiser.state_dict()["version"] == STATE_VERSION  # saved in the new format


def test_an_old_state_with_an_ask_pending_saves_as_it_was_until_told():
    case = read_archive(OLD_STATES)["cases"]["bounds_pending"]
    optimiser = CMAESOptimiser(np.zeros(4), 1.0, seed=0)
    optimiser.load_state_dict(case["state"])
    again = CMAESOptimiser(np.zeros(4), 1.0, seed=0)

    again.load_state_dict(through_a_file(optimiser.state_dict()))  # the old state
    again.tell(case["pending_candidates"], case["pending_fitness"])

    np.testing.assert_array_equal(again.ask(), case["next_candidates"][0])


def test_a_run_folder_saved_before_plain_data_loads_resumes_and_replays(capsys):
    config = enjoy.read_config(OLD_RUN)
    model = enjoy.load_model(config, OLD_RUN, make_env(config))

    assert (model.optimiser.generation, model.optimiser.num_evaluations) == (1, 8)
    expected = np.load(OLD_RUN / "expected_next_candidates.npy")
    np.testing.assert_array_equal(model.optimiser.ask(), expected)
    assert enjoy.main(["--run", str(OLD_RUN)]) == pytest.approx(6.471262645794641)
