"""``study compare``: two studies' verdicts side by side, each on the paper's measure and
on its honest score (at the checkpoints where it has them, else its final controllers
replayed), each cell the verdict its own report gives with the figure that decided it."""

import csv
import re
import sqlite3

import pytest

from baselines.study import __main__ as cli
from baselines.study import verdicts
from baselines.study.data import load
from baselines.study.replay import replay_study
from baselines.study.report import compare_studies, write_report
from baselines.study.report.compare import NO_HONEST, NOT_MEASURABLE
from baselines.study.report.compare import summary as compare_summary
from baselines.study.runner import StudySettings, run_study

FRAMEWORKS = ["cpg-revde", "ann-revde", "drl-ppo"]
#: the paper's 1000 evaluations, so that the claims are judged, of 5 control steps each
SETTINGS = StudySettings(evaluations=1000, physics="fast", max_episode_steps=5)
OWN = "implicitfast:0.002"  # the fast preset's integration
N_BOOT = 100


@pytest.fixture(scope="module")
def studies(tmp_path_factory):
    """Two tiny studies: one whose checkpoints were replayed (3 starts), one whose runs
    stored no checkpoints (as the committed study's) and whose final controllers were
    replayed from the honest score's 20 starts, under its own integration and rk4."""
    root = tmp_path_factory.mktemp("compare")
    checkpointed, final = root / "checkpointed.sqlite", root / "final.sqlite"
    run_study(checkpointed, FRAMEWORKS, ["snake"], 2, SETTINGS, workers=2, progress=False)
    replay_study(checkpointed, [], draws=3, progress=False)
    run_study(final, FRAMEWORKS, ["gecko"], 2, SETTINGS, workers=2, progress=False)
    with sqlite3.connect(final) as conn:
        conn.execute("DELETE FROM checkpoints")
    replay_study(final, ["rk4:0.001"], draws=20, progress=False)
    return checkpointed, final


def summary(db, out):
    """The verdicts at a glance of ``db``'s own report: reading -> claim -> verdict."""
    write_report(db, out, n_boot=N_BOOT)
    with open(out / "verdicts_summary.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    readings = [name for name in rows[0] if name not in ("number", "claim")]
    return {name: {int(r["number"]): r[name] for r in rows} for name in readings}


def test_each_cell_is_the_verdict_of_that_reading_in_the_studys_own_report(studies, tmp_path):
    checkpointed, final = studies
    table = compare_studies({"a": checkpointed, "b": final}, n_boot=N_BOOT)
    assert list(table.header) == [
        "number", "claim",
        "a: learning's best", "a: honest, at the checkpoints",
        "b: learning's best", f"b: replayed, {OWN}",
    ]  # fmt: skip
    assert [row[0] for row in table.rows] == list(range(1, 9))
    columns = {name: {row[0]: cell for row, cell in ((r, r[i]) for r in table.rows)}
               for i, name in enumerate(table.header)}  # fmt: skip
    for claim in (2, 3, 4):
        assert columns[f"b: replayed, {OWN}"][claim] == NOT_MEASURABLE
    assert "efficiency not measurable (final controllers only)" in columns[f"b: replayed, {OWN}"][8]
    for label, db in (("a", checkpointed), ("b", final)):
        own = summary(db, tmp_path / label)
        for name in own:
            column = f"{label}: {name}"
            if column not in columns:
                continue  # the readings compare leaves out: without, other integrations
            for number, verdict in own[name].items():
                cell = columns[column][number]
                if verdict == "—":
                    assert cell == NOT_MEASURABLE
                else:
                    assert cell == verdict or cell.startswith(f"{verdict}: "), (column, number)
    # a claim judged carries its deciding figure and interval
    assert re.fullmatch(r"[a-z ]+: -?\d+\.\d\d \[-?\d+\.\d\d, -?\d+\.\d\d\]", columns[
        "a: learning's best"][1])  # fmt: skip


def test_the_figure_of_claim_1_is_its_ratio_of_the_means_and_interval(studies):
    found = verdicts.judge(load(studies[0]), n_boot=N_BOOT)[0]
    point, low, high = map(float, re.fullmatch(r"(.+) \[(.+), (.+)\]", found.figure).groups())
    assert low <= point <= high
    assert f"ratio of the means {found.figure} ({found.verdict})" in found.measured
    table = compare_studies({"a": studies[0], "b": studies[1]}, n_boot=N_BOOT)
    assert table.rows[0][2] == f"{found.verdict}: {found.figure}"


def test_the_command_writes_and_prints_the_table(studies, tmp_path, capsys):
    out = tmp_path / "compared"
    argv = ["compare", "--db", str(studies[0]), "--label", "this suite's task",
            "--db", str(studies[1]), "--label", "as-run", "--out", str(out),
            "--bootstrap", str(N_BOOT)]  # fmt: skip
    assert cli.main(argv) == 0
    printed = capsys.readouterr().out
    assert printed == (out / "verdicts_compared_summary.md").read_text()
    table = (out / "verdicts_compared.md").read_text()
    assert printed.endswith("\n" + table)
    assert table.startswith(
        "| # | the paper's claim | this suite's task: learning's best | this suite's task: "
        f"honest, at the checkpoints | as-run: learning's best | as-run: replayed, {OWN} |"
    )
    assert len(table.splitlines()) == 2 + 8
    # the answer above it: each column's claims by verdict, then where the studies differ
    lines = printed[: -len(table) - 1].splitlines()
    assert len(lines) == 4 + 2
    assert lines[0].startswith("- **this suite's task: learning's best**: ")
    assert lines[3].startswith(f"- **as-run: replayed, {OWN}**: ")
    assert lines[4].startswith("- On the paper's measure, this suite's task against as-run: ")
    assert lines[5].startswith("- On the honest score, this suite's task against as-run: ")
    with open(out / "verdicts_compared.csv", newline="") as f:
        assert len(list(csv.reader(f))) == 1 + 8
    assert cli.main(["compare", "--db", str(studies[0]), "--db", str(studies[1]), "--out",
                     str(out), "--bootstrap", str(N_BOOT)]) == 0  # fmt: skip
    assert "| checkpointed: learning's best |" in capsys.readouterr().out  # the file's stem


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--db", "{a}", "--db", "{root}/missing.sqlite"], "no database {root}/missing.sqlite"),
        (["--db", "{a}", "--db", "{root}/afile"], "afile is not an SQLite database"),
        (["--db", "{a}"], "compare needs two or more --db, got 1"),
        (["--db", "{a}", "--db", "{a}"], "two studies named 'checkpointed'"),
        (["--db", "{a}", "--db", "{b}", "--label", "x"], "give one for every --db or none"),
        (["--db", "{a}", "--db", "{b}", "--out", "{root}/afile"], "is a file, not a folder"),
        (["--db", "{a}", "--db", "{b}", "--bootstrap", "0"], "--bootstrap must be in"),
    ],
)
def test_a_bad_compare_ends_in_one_line_with_status_2(studies, tmp_path, argv, message, capsys):
    (tmp_path / "afile").write_text("not a database\n")
    names = {"a": studies[0], "b": studies[1], "root": tmp_path}
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["compare", *(arg.format(**names) for arg in argv)])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message.format(**names) in err, err


def test_a_study_without_an_honest_score_gets_a_column_that_says_so(studies, tmp_path):
    checkpointed, final = studies
    bare = tmp_path / "bare.sqlite"
    bare.write_bytes(final.read_bytes())
    with sqlite3.connect(bare) as conn:  # neither checkpoints nor replays of its own
        conn.execute("DELETE FROM replays")
    table = compare_studies({"a": checkpointed, "bare": bare}, n_boot=N_BOOT)
    assert list(table.header)[-2:] == ["bare: learning's best", "bare: honest score (none)"]
    assert {row[-1] for row in table.rows} == {NO_HONEST}
    assert all(row[-2] != NO_HONEST for row in table.rows)  # its learning is judged all the same


def test_the_summary_lists_each_cells_verdict_and_the_claims_that_differ():
    outcomes = {
        "suite": {"learning's best": {1: "cannot tell", 2: "does not hold", 3: "holds"},
                  "honest": {1: "does not hold", 2: NOT_MEASURABLE, 3: "holds"}},
        "as-run": {"learning's best": {1: "holds", 2: "does not hold", 3: "holds"},
                   "honest score (none)": {1: NO_HONEST, 2: NO_HONEST, 3: NO_HONEST}},
    }  # fmt: skip
    assert compare_summary(outcomes).splitlines() == [
        "- **suite: learning's best**: cannot tell 1; does not hold 2; holds 3.",
        f"- **suite: honest**: does not hold 1; {NOT_MEASURABLE} 2; holds 3.",
        "- **as-run: learning's best**: holds 1, 3; does not hold 2.",
        f"- **as-run: honest score (none)**: {NO_HONEST} 1, 2, 3.",
        "- On the paper's measure, suite against as-run: the verdicts differ on claims "
        "1 (cannot tell / holds).",
        "- On the honest score, suite against as-run: the verdicts differ on claims "
        f"1 (does not hold / {NO_HONEST}), 2 ({NOT_MEASURABLE} / {NO_HONEST}), "
        f"3 (holds / {NO_HONEST}).",
    ]
