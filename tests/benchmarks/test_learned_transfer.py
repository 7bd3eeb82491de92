"""The learned-transfer benchmark learns the study's run again (the same best fitness),
replays it exactly under its own integration, and resumes from its file."""

import json

import pytest

from baselines.study.runner import StudySettings, run_study
from benchmarks import learned_transfer

TINY = ["--evaluations", "10", "--max-episode-steps", "5", "--physics", "fast"]


def test_the_relearned_run_is_the_studys_and_replays_its_best(tmp_path, capsys):
    db = tmp_path / "study.sqlite"
    run_study(db, ["cpg-revde"], ["gecko"], 1, StudySettings(10, "fast", 5), workers=1,
              progress=False)  # fmt: skip
    out = tmp_path / "transfer.json"
    argv = ["--robots", "gecko", "--frameworks", "cpg-revde", *TINY, "--against",
            "rk4:0.0005", "--draws", "2", "--study-db", str(db), "--out", str(out)]  # fmt: skip
    results = learned_transfer.main(argv)
    run = results["runs"]["cpg-revde/gecko"]
    assert run["study_cm_s"] == pytest.approx(run["best_cm_s"], rel=1e-12)
    assert run["own"][0] == pytest.approx(run["best_cm_s"], rel=1e-9)  # the best, replayed
    assert len(run["own"]) == 2 and list(run["against"]) == ["rk4:0.0005"]
    assert len(run["against"]["rk4:0.0005"]) == 2 and len(run["vector"]) > 0
    assert "(same)" in capsys.readouterr().out
    assert json.loads(out.read_text()) == results
    assert learned_transfer.main([*argv, "--report"]) == results
