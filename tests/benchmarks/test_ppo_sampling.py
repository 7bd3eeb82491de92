"""The PPO sampling benchmark scores a study's final policies by mean action and sampled."""

import json

import numpy as np

from baselines.study import StudySettings, run_study
from benchmarks import ppo_sampling


def test_final_policies_are_scored_both_ways_and_the_results_resume(tmp_path, capsys):
    db = tmp_path / "study.sqlite"
    settings = StudySettings(evaluations=20, physics="fast", max_episode_steps=5)
    run_study(db, ["drl-ppo"], ["gecko"], 2, settings, workers=1, progress=False)
    out = tmp_path / "sampling.json"
    argv = ["--db", str(db), "--draws", "3", "--out", str(out), "--quiet"]
    results = ppo_sampling.main(argv)
    runs = results["runs"]
    assert sorted(runs) == ["gecko/0", "gecko/1"]
    for entry in runs.values():
        assert len(entry["mean_action_speeds"]) == len(entry["sampled_speeds"]) == 3
        assert entry["mean_action"] == np.mean(entry["mean_action_speeds"])
        # an untrained policy's actions have a standard deviation near its initial 1 rad
        assert 0.5 < entry["action_sd"] < 1.5
        assert entry["sampled_speeds"] != entry["mean_action_speeds"]
    printed = capsys.readouterr().out
    assert "sampled/mean" in printed and "of 2 runs" in printed
    assert json.loads(out.read_text()) == results
    assert ppo_sampling.main([*argv, "--report"]) == results
