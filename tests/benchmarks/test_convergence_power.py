"""The convergence benchmark's verdicts resampled: an integration that reproduces the
reference passes firmly, one that scrambles it fails firmly, one near the line is undecided."""

import json

import numpy as np
import pytest

from benchmarks import convergence_power
from benchmarks.convergence import CHAOS, PAPER, REFERENCE, with_option


def _entry(fitness):
    return {"fitness": list(map(float, fitness)), "diverged": [False] * len(fitness)}


def _results(tmp_path, candidates: dict[str, np.ndarray]):
    rng = np.random.default_rng(0)
    reference = rng.uniform(0.1, 3.0, 15)
    runs = {REFERENCE: _entry(reference), PAPER: _entry(reference * rng.normal(1, 0.02, 15))}
    for setting, fitness in candidates.items():
        runs[setting] = _entry(fitness)
        runs[with_option(setting, CHAOS)] = _entry(fitness * (1 + 1e-9))  # no chaos
    results = {"model": "paper", "controllers": 15, "reference": REFERENCE,
               "robots": {"gecko": {"cpg": runs}}}  # fmt: skip
    out = tmp_path / "convergence.json"
    out.write_text(json.dumps(results))
    return out, reference


def test_a_reproducing_integration_passes_firmly_and_a_scrambling_one_fails_firmly(tmp_path):
    rng = np.random.default_rng(1)
    _, reference = _results(tmp_path, {})  # the reference the candidates are made from
    out, _ = _results(tmp_path, {
        "euler:0.0005": reference * rng.normal(1, 0.01, 15),  # within 1%, same order
        "euler:0.002": rng.permutation(reference),  # the same speeds, gait by gait anyhow
    })  # fmt: skip
    lines = convergence_power.main(["--out", str(out), "--robots", "gecko", "--kinds", "cpg",
                                    "--candidates", "euler:0.0005", "euler:0.002",
                                    "--resamples", "200"])  # fmt: skip
    text = "\n".join(lines)
    assert "euler:0.0005: of 1 robots, passes firmly 1, fails firmly 0, undecided 0" in text
    assert "euler:0.002: of 1 robots, passes firmly 0, fails firmly 1, undecided 0" in text


def test_the_same_seed_gives_the_same_shares_and_bad_flags_are_refused(tmp_path, capsys):
    rng = np.random.default_rng(2)
    out, reference = _results(tmp_path, {})
    order = np.argsort(reference)
    near = reference.copy()
    near[order[::3]] = near[np.roll(order[::3], 1)]  # a few gaits swapped: near the line
    out, _ = _results(tmp_path, {"euler:0.001": near * rng.normal(1, 0.03, 15)})
    argv = ["--out", str(out), "--kinds", "cpg", "--robots", "gecko", "--candidates",
            "euler:0.001", "--resamples", "100"]  # fmt: skip
    lines = convergence_power.main(argv)
    assert "passes firmly 0, fails firmly 0, undecided 1" in "\n".join(lines)
    assert convergence_power.main(argv) == lines
    for bad, message in (("--resamples=3", "--resamples"), ("--firm=1.5", "--firm")):
        with pytest.raises(SystemExit) as exit_:
            convergence_power.main([*argv, bad])
        assert exit_.value.code == 2 and message in capsys.readouterr().err
    with pytest.raises(SystemExit):
        convergence_power.main(["--out", str(tmp_path / "none.json"), "--candidates", "x:1"])
    assert "no stored results" in capsys.readouterr().err


def test_a_family_whose_reference_diverged_is_judged_against_the_fallback(tmp_path):
    rng = np.random.default_rng(3)
    _, reference = _results(tmp_path, {})
    out, _ = _results(tmp_path, {"euler:0.0005": reference * rng.normal(1, 0.01, 15)})
    results = json.loads(out.read_text())
    runs = results["robots"]["gecko"]["cpg"]
    runs["rk4:0.0001"] = runs[REFERENCE]  # the fine step holds: the same gaits
    runs[REFERENCE] = {"fitness": [0.0] * 15, "diverged": [True] * 15}  # the coarse blew up
    results["fallback_references"] = ["rk4:0.0001"]
    out.write_text(json.dumps(results))
    argv = ["--out", str(out), "--robots", "gecko", "--kinds", "cpg",
            "--candidates", "euler:0.0005", "--resamples", "100"]  # fmt: skip
    text = "\n".join(convergence_power.main(argv))
    assert f"reference {REFERENCE} then rk4:0.0001" in text
    assert "passes firmly 1, fails firmly 0" in text
    results["fallback_references"] = []  # no reference held: the robot is not judged
    out.write_text(json.dumps(results))
    assert "euler:0.0005: of" not in "\n".join(convergence_power.main(argv))
