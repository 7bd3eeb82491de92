"""The screen evaluates the same controllers under every condition, resumes from its
file, and reports the order at the start."""

import json

import numpy as np

from benchmarks import screen


def test_the_screen_pairs_its_conditions_and_resumes(tmp_path, capsys):
    out = tmp_path / "screen.json"
    argv = ["--robots", "gecko", "--controllers", "10", "--episode-steps", "5",
            "--integration", "euler:0.002", "--threads", "1", "--out", str(out)]  # fmt: skip
    results = screen.main(argv)
    row = results["robots"]["gecko"]
    assert sorted(row["cpg-revde"]) == sorted(screen.CONDITIONS)
    assert "cpg-damping" not in row["ann-revde"] and "cpg-code" not in row["drl-ppo"]
    for framework in screen.FRAMEWORKS:
        for entry in row[framework].values():
            assert len(entry["speed_cm_s"]) == 10
    # the same CPGs under another CPG: different targets, so other speeds
    cpg = row["cpg-revde"]
    assert cpg["cpg-code"]["speed_cm_s"] != cpg["paper"]["speed_cm_s"]
    # the PPO episodes are sampled: ten episodes of one policy differ from each other
    assert len(set(row["drl-ppo"]["paper"]["speed_cm_s"])) == 10
    printed = capsys.readouterr().out
    assert "order at the start" in printed and "as-run" in printed
    assert json.loads(out.read_text()) == results
    again = screen.main([*argv, "--report"])  # from the file, nothing evaluated
    assert again == results
    table = screen.summary(results, ["gecko"])
    ranks = {f: table["paper"][f]["best_of_10"] for f in screen.FRAMEWORKS}
    first = max(ranks, key=ranks.get)
    assert table["paper"][first]["first"] == 1
    assert table["paper"]["ann-revde"]["best"] == np.max(row["ann-revde"]["paper"]["speed_cm_s"])


def test_a_condition_gives_the_cpg_its_own_runs_damping_and_oscillators():
    env, cpg = screen.setting("cpg-revde", "as-run")
    assert env["damping"] == env["root_damping"] == 1.0 and env["core_density"] == 1000.0
    assert cpg == {"integrator": "rk4", "initial_state": np.pi / 4, "output": "clip"}
    env, cpg = screen.setting("ann-revde", "as-run")
    assert "damping" not in env and cpg == {}
