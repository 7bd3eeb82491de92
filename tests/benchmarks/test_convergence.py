"""The convergence benchmark judges candidates family by family against its reference,
and a paper step that blows up is no floor."""

import json

import pytest

from benchmarks import convergence

GOOD = {"spearman": 0.95, "median_relative_difference": 0.05, "mann_whitney_p": 0.5}


def _agreement(**changes):
    return {**GOOD, "diverged": 0, **changes}


def test_a_paper_step_that_blows_up_leaves_the_chaos_floor_to_decide():
    rough = _agreement(spearman=0.6, median_relative_difference=0.3)
    blown = _agreement(spearman=float("nan"), diverged=15)
    calm, chaotic = _agreement(spearman=0.99), _agreement(spearman=0.5)
    assert convergence.passes(_agreement(), blown, calm)  # good enough on its own
    assert not convergence.passes(rough, blown, calm)  # reproducible gaits, not reproduced
    assert convergence.passes(rough, blown, chaotic)  # chaotic: the distribution decides
    # where the paper step holds, being as close as it is passes
    assert convergence.passes(rough, _agreement(spearman=0.5, median_relative_difference=0.4), calm)
    assert not convergence.passes(_agreement(diverged=1), calm, calm)


def test_periodic_gaits_are_a_family_and_the_reference_is_recorded(tmp_path, capsys):
    out = tmp_path / "convergence.json"
    argv = ["--model", "fast", "--robots", "gecko", "--controllers", "3", "--kinds", "periodic",
            "--candidates", "implicitfast:0.004", "--reference", "implicitfast:0.001",
            "--threads", "1", "--out", str(out)]  # fmt: skip
    results = convergence.main(argv)
    assert results["reference"] == "implicitfast:0.001"
    runs = results["robots"]["gecko"]["periodic"]
    assert len(runs["implicitfast:0.004"]["fitness"]) == 3
    assert "cpg" not in results["robots"]["gecko"]
    assert "periodic" in capsys.readouterr().out
    assert json.loads(out.read_text()) == results
    with pytest.raises(SystemExit):  # another reference, the same file
        convergence.main([*argv[:-2], "--reference", "euler:0.001", "--out", str(out)])


def test_the_backlash_floor_starts_every_hinge_off_its_rest_angle():
    import numpy as np

    from baselines.controllers import PeriodicController
    from modbot_gym import SUITE_SPECS, ModBotEnv

    body = ModBotEnv(SUITE_SPECS["gecko"]).body
    params = PeriodicController.from_body(body).sample_initial_population(
        np.random.default_rng(0), 2
    )
    setting = "implicitfast:0.004"
    still, *_ = convergence.evaluate(SUITE_SPECS["gecko"], "fast", "periodic", params, setting)
    noisy = f"{setting}:{convergence.START_NOISE}=0.01"
    moved, *_ = convergence.evaluate(SUITE_SPECS["gecko"], "fast", "periodic", params, noisy)
    again, *_ = convergence.evaluate(SUITE_SPECS["gecko"], "fast", "periodic", params, noisy)
    assert not np.array_equal(still, moved)
    np.testing.assert_array_equal(moved, again)  # seeded starts


def test_a_candidate_with_options_gets_its_own_chaos_floor(tmp_path):
    assert convergence.with_option("euler:0.001", "core_mass=2") == "euler:0.001:core_mass=2"
    joined = convergence.with_option("euler:0.001:cone=elliptic", "core_mass=2")
    assert joined == "euler:0.001:cone=elliptic,core_mass=2"
    candidate = "implicitfast:0.004:self_collision=0,iterations=10"
    argv = ["--model", "fast", "--robots", "gecko", "--controllers", "2", "--kinds", "cpg",
            "--candidates", candidate, "--reference", "implicitfast:0.002",
            "--threads", "1", "--out", str(tmp_path / "c.json")]  # fmt: skip
    runs = convergence.main(argv)["robots"]["gecko"]["cpg"]
    assert convergence.with_option(candidate, convergence.CHAOS) in runs
    assert len(runs[candidate]["fitness"]) == 2


def test_a_link_as_the_results_file_is_refused_and_its_target_untouched(tmp_path):
    victim = tmp_path / "victim"
    victim.write_text("keep")
    (tmp_path / "out.json").symlink_to(victim)
    argv = ["--model", "fast", "--robots", "gecko", "--controllers", "2", "--kinds", "cpg",
            "--candidates", "implicitfast:0.004", "--out", str(tmp_path / "out.json")]  # fmt: skip
    with pytest.raises(SystemExit):
        convergence.main(argv)
    with pytest.raises(OSError, match="link"):
        convergence.save(tmp_path / "out.json", {"robots": {}})
    assert victim.read_text() == "keep"


def test_the_distribution_test_is_holm_adjusted_over_the_robots_and_families():
    # 20 robots of one chaotic family: one p of 0.01 is what chance gives among 20 tests
    names = [f"r{i}" for i in range(20)]
    chaotic = _agreement(spearman=0.3, median_relative_difference=0.5)

    def score(name, kind, setting, against=None):
        p = 0.01 if (name, setting) == ("r0", "candidate") else 0.6
        return {**chaotic, "mann_whitney_p": p}

    assert convergence.judge("candidate", names, ["ann"], score) == []
    assert convergence.judge("candidate", names[:1], ["ann"], score)  # alone it fails


def test_a_reference_that_diverges_falls_back_to_the_next_and_none_is_not_judged(
    tmp_path, monkeypatch, capsys
):
    import numpy as np

    from modbot_gym import SUITE_SPECS

    # a fake simulator: the coarse reference blows up on gecko (every gait scores 0),
    # the fine one holds; on spider both blow up
    def evaluate(spec, model, kind, params, setting, threads=0):
        n, spider = len(params), spec == SUITE_SPECS["spider"]
        blown = setting.startswith("rk4:0.0001") or (setting.startswith("rk4:") and spider)
        if blown:
            return np.zeros(n), np.ones(n, bool), 0.1
        fitness = np.linspace(0.5, 2.0, n) * (1.001 if "euler" in setting else 1.0)
        return fitness, np.zeros(n, bool), 0.2

    monkeypatch.setattr(convergence, "evaluate", evaluate)
    out = tmp_path / "c.json"
    argv = ["--model", "as-run-cpg", "--robots", "gecko", "spider", "--controllers", "4",
            "--kinds", "cpg", "--candidates", "euler:0.0005", "--chaos", "euler:0.0005",
            "--reference", "rk4:0.0001", "rk4:0.00005", "--out", str(out)]  # fmt: skip
    results = convergence.main(argv)
    gecko = results["robots"]["gecko"]["cpg"]
    assert "rk4:0.00005" in gecko  # evaluated because rk4:0.0001 diverged
    assert results["fallback_references"] == ["rk4:0.00005"]
    report = capsys.readouterr().out
    assert "judged against rk4:0.00005, the references before it diverging: gecko cpg" in report
    assert "not judged, every reference stored diverged: spider" in report
    assert "euler:0.0005" in report and "1/1" in report  # gecko passes against the fallback
    # the fallbacks are the file's: a resume naming only the first reference keeps them
    again = convergence.main([*argv[:-5], "--reference", "rk4:0.0001", "--out", str(out),
                              "--report"])  # fmt: skip
    assert again["fallback_references"] == ["rk4:0.00005"]
