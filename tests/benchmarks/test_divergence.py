"""The divergence benchmark finds the evaluations an unstable step loses, rechecks them,
and resumes from its file."""

import json

from benchmarks import divergence


def test_an_unstable_step_diverges_where_a_stable_one_does_not(tmp_path, capsys):
    out = tmp_path / "divergence.json"
    argv = ["--robots", "gecko", "--controllers", "2", "--kinds", "cpg", "ann", "noise",
            "--settings", "euler:0.001",
            "euler:0.02", "--recheck", "euler:0.001", "--out", str(out)]  # fmt: skip
    results = divergence.main(argv)
    row = results["robots"]["gecko"]
    for kind in ("cpg", "ann", "noise"):
        assert row[f"{kind} euler:0.001"]["diverged"] == []
        lost = row[f"{kind} euler:0.02"]  # omega dt = sqrt(5 / 1e-4) * 0.02, far past 2
        assert lost["diverged"] == [0, 1]
        assert lost["rechecks"]["euler:0.001"]["diverged"] == [False, False]
    printed = capsys.readouterr().out
    assert "0 | 0 | 0 of 2" in printed and "2 | 2 | 2 of 2" in printed
    assert "under euler:0.001" in printed
    assert json.loads(out.read_text()) == results
    again = divergence.main([*argv, "--report"])  # from the file, nothing evaluated
    assert again == results
