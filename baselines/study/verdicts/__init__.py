"""The verdict on each claim of the paper, computed from a study's data.

Every claim gets a measurement with a 95% interval or a test, and one of three verdicts:

- **holds**: the measurement says what the paper says, beyond its uncertainty;
- **does not hold**: it says otherwise, beyond its uncertainty;
- **cannot tell**: its uncertainty covers both; **cannot tell (budget)** where the
  study's runs stop before the evaluations the claim is about; **cannot tell
  (checkpoints)** where a reading at the checkpoints is too coarse to place what the
  claim is about (:mod:`~baselines.study.verdicts.at_checkpoints`).

:func:`judge` returns them as :class:`Verdict` records, the verdict an :class:`Outcome`
(:mod:`~baselines.study.verdicts.rules`, with the rules every judge applies) and its
``figure`` the number(s) that decided it with their interval, in a few characters (claim
1: the ratio of the means; 2: the difference at 100 and where it stays above 0; 3: at
each evaluation the leader's difference from its closest rival; 4: the reaches; 5: the
counts; 6: the SD's tests; 7: the slopes and p values; 8: its parts' verdicts); the
claims' judges are :mod:`~baselines.study.verdicts.claims_1_to_4` and
:mod:`~baselines.study.verdicts.claims_5_to_8`.

The rules, fixed when 10 of the study's 300 runs were done (one repetition of four
robots, too few to decide any verdict):

- Intervals are stratified bootstrap 95% intervals (percentiles 2.5 and 97.5; repetitions
  resampled within each framework and robot) of the statistic the paper plots: the mean
  over robots of each robot's mean best-so-far curve.
- "About x" means x ± 25%. A claim of about x holds when the interval lies inside
  [0.75 x, 1.25 x], does not hold when it lies outside, and cannot be told otherwise.
- "A is ahead of B" holds when the interval of A − B lies above 0 and does not hold when
  it lies below; "no difference" holds when the interval covers 0.
- A claim of several parts holds when every part holds, does not hold when any part does
  not, and cannot be told otherwise.
- Per-robot significance is :func:`baselines.study.significance.robot_tests` (Mann–Whitney U,
  Holm within the robot, α = 0.05); trends over robots use ``scipy.stats.linregress``
  (claim 7) and paired Wilcoxon signed-rank tests (claim 6), Holm-corrected together
  (for claim 6, the two tests of each measure).

Added when the study was done (issue 26, point 5), for the readings a reviewer would
dispute; the deciders of claims 1 and 6 are those fixed before:

- Claim 1's "twice" is read three ways, each with its interval and verdict shown: the
  ratio of the means over robots, which decides (the paper's mean-fitness figure plots
  the mean over robots, so its "twice" is a ratio of those means), the mean of the
  per-robot ratios and their geometric mean (which weigh every robot alike, however
  fast; the arithmetic one leans to the robots where CPG+RevDE is slow).
- Claim 5's counts of robots where a framework is significantly best get intervals: the
  same resampling of the runs, every robot tested again and the robots recounted
  (:mod:`~baselines.study.verdicts.claims_5_to_8`, its own random stream). A count holds
  when its interval lies in the paper's range, does not hold when it lies above, or below
  where the means rule out more repetitions lifting it, and cannot be told otherwise.
  (Before, the point counts decided.)
- Claim 6 is judged on two spreads of each robot's runs: the SD, which decides (the
  paper's claim and its bands are absolute), and the CV, the SD over the robot's mean. A
  slower framework's runs spread less in cm/s for its speed alone, so where the two
  disagree the verdict says that "holds" is a scale effect.
- Each claim is about the evaluations it names, and its final results about the paper's
  1000: a study whose runs learned for fewer cannot judge it (cannot tell (budget)), and
  a longer study's curves are judged cut at 1000. (Before, the counts were scaled to a
  smaller budget, which judged a 20-evaluation study's "after 370" at evaluation 7.)

Added with the checkpoints' honest scores (``study replay``), the reading "honest, at the
checkpoints" (:func:`checkpoint_reading`, :mod:`~baselines.study.verdicts.at_checkpoints`):
the same rules and resamples on the mean speed over perturbed starts (20 by default) of
each run's best-so-far controller at the checkpoints 100, 200, 600 and 1000, in place of
the best speed so far:

- Claims 1, 5, 6 and 7, and claim 8's efficacy and robustness, are judged on the scores
  at checkpoint 1000; claim 3 at the checkpoints 200, 600 and 1000; claim 8's efficiency
  ("within the budget") on the curve at the checkpoints.
- Claim 2's first part at checkpoint 100; its "above 0 from 250 or earlier" holds where
  the interval is above 0 at every checkpoint from 200 on, does not hold where it is not
  above 0 at 600 (or lies below 0 at 1000), and cannot tell (checkpoints) where it is
  above from 600 on but not at 200.
- Claim 4's reach is bracketed by the first checkpoint at which it is reached and the
  one before, across 95% of resamples: it holds where the bracket lies inside x ± 25%,
  does not hold where it lies outside (or nothing is reached by 1000), and cannot tell
  (checkpoints) otherwise; with these checkpoints it can never hold.
- A claim whose checkpoints a study did not store cannot tell (checkpoints); a part
  left open by the checkpoints alone leaves its claim so too
  (:func:`~baselines.study.verdicts.rules.combine`).

A study with fewer than 20 robots or fewer than 5 repetitions is judged by the same rules,
its verdicts marked preliminary by :func:`preliminary`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from baselines.study.data import StudyData
from baselines.study.verdicts import at_checkpoints
from baselines.study.verdicts.at_checkpoints import checkpoint_reading
from baselines.study.verdicts.claims_1_to_4 import claim_1, claim_2, claim_3, claim_4
from baselines.study.verdicts.claims_5_to_8 import claim_5, claim_6, claim_7, claim_8
from baselines.study.verdicts.rules import (
    ANN,
    CANNOT_TELL,
    CPG,
    DIVERGED_LIMIT,
    PAPER_BUDGET,
    PAPER_ROBOTS,
    PPO,
    Curves,
    Measurement,
    Outcome,
    Verdict,
    fewest_repetitions,
    lacking,
    repetition_counts,
)

__all__ = [
    "DIVERGED_LIMIT",
    "FINAL_CLAIMS",
    "FINAL_PARTS",
    "Outcome",
    "Verdict",
    "checkpoint_reading",
    "judge",
    "preliminary",
    "without_diverging",
]


@dataclass(frozen=True)
class _Claim:
    """A claim of the paper: what it states and where, the frameworks it needs, the
    evaluations it is about (the final results are the paper's 1000) and its judge,
    ``measure(data, curves)``; ``spread``: whether it is about the spread across
    repetitions (which needs two or more); ``stream``: for a judge that resamples the runs
    itself, ``measure(data, curves, n_boot, rng)``, its random stream: 0 the curves'
    (continued), k the stream of ``(seed, k)``; on a reading at checkpoints
    (``data.evaluations``), ``checkpoints``: those it reads, and ``at_checkpoints``: its
    judge there, where not ``measure``."""

    claim: str
    where: str
    needed: tuple[str, ...]
    evaluations: tuple[int, ...]
    measure: Callable[..., Measurement]
    spread: bool = False
    stream: int | None = None
    checkpoints: tuple[int, ...] = (PAPER_BUDGET,)
    at_checkpoints: Callable[..., Measurement] | None = None


_CLAIMS = [
    _Claim(
        "ANN+RevDE reaches about twice CPG+RevDE's fitness after 1000 evaluations.",
        "Results, Efficacy (the mean-fitness figure)",
        (ANN, CPG),
        (1000,),
        claim_1,
    ),
    _Claim(
        "ANN+RevDE and DRL+PPO do not differ significantly at first; after about 200 "
        "evaluations ANN+RevDE is clearly higher.",
        "Results, Efficacy (the mean-fitness figure)",
        (ANN, PPO),
        (100, 200, 1000),
        claim_2,
        checkpoints=(100, PAPER_BUDGET),
        at_checkpoints=at_checkpoints.claim_2,
    ),
    _Claim(
        "At 200 evaluations DRL+PPO has the highest mean fitness; at 600 and 1000 "
        "ANN+RevDE is ahead.",
        "Results, Efficacy (boxplots at three budgets)",
        (ANN, PPO, CPG),
        (200, 600, 1000),
        claim_3,
        checkpoints=(200, 600, 1000),
    ),
    _Claim(
        "ANN+RevDE reaches CPG+RevDE's final level after about 370 evaluations and "
        "DRL+PPO's after about 730.",
        "Results, Efficiency",
        (ANN, PPO, CPG),
        (370, 730, 1000),
        claim_4,
        at_checkpoints=at_checkpoints.claim_4,
    ),
    _Claim(
        "ANN+RevDE is significantly best on 16 of the 20 robots, DRL+PPO on 3.",
        "Results, Robustness; Conclusions",
        (ANN, PPO, CPG),
        (1000,),
        claim_5,
        stream=5,  # its own: the other claims' intervals stay as they were
    ),
    _Claim(
        "CPG+RevDE is the most stable: the narrowest bands and the lowest SD across runs.",
        "Results, Robustness (per-robot curves); Conclusions",
        (CPG, ANN, PPO),
        (1000,),
        claim_6,
        spread=True,
    ),
    _Claim(
        "Fitness falls with the number of controller parameters for ANN+RevDE and "
        "DRL+PPO, and rises with it for CPG+RevDE.",
        "Results, Efficacy (the parameters-against-fitness panel)",
        (ANN, PPO, CPG),
        (1000,),
        claim_7,
    ),
    _Claim(
        "Overall, ANN+RevDE is the best framework in efficacy, efficiency and robustness.",
        "Conclusions",
        (ANN, PPO, CPG),
        (1000,),
        claim_8,
        stream=0,
    ),
]


#: The claims that rest on final speeds, which a replay of the learned controllers can
#: judge again: 1, 5, 6, 7 wholly, 8 in its efficacy and robustness parts (its efficiency
#: part, like claims 2, 3 and 4, rests on the learning curves).
FINAL_CLAIMS = (1, 5, 6, 7, 8)
#: The claims of FINAL_CLAIMS that a replay judges in part, and which part.
FINAL_PARTS = {8: "its efficacy and robustness parts"}


def _short(data: StudyData, claim: _Claim) -> str | None:
    """Why the study's budget cannot judge the claim, or None where it reaches the
    evaluations the claim is about."""
    if data.learned_for >= max(claim.evaluations):
        return None
    counts = [str(e) for e in claim.evaluations]
    named = counts[0] if len(counts) == 1 else ", ".join(counts[:-1]) + " and " + counts[-1]
    runs = "learning stops at" if data.learning else "replayed runs learned for"
    plural = "s" if len(counts) > 1 else ""
    return f"it is about evaluation{plural} {named}; this study's {runs} {data.learned_for}"


def _at_paper_budget(data: StudyData) -> StudyData:
    """Learning curves longer than the paper's budget cut at it: the claims are about its
    evaluations (a study's own budget shows in the rest of its report)."""
    if data.evaluations and data.evaluations[-1] > PAPER_BUDGET:
        keep = [i for i, e in enumerate(data.evaluations) if e <= PAPER_BUDGET]
        return replace(
            data,
            budget=len(keep),
            curves={key: c[:, keep] for key, c in data.curves.items()},
            evaluations=tuple(data.evaluations[i] for i in keep),
        )
    if not data.learning or data.evaluations or data.budget <= PAPER_BUDGET:
        return data
    return replace(
        data,
        budget=PAPER_BUDGET,
        curves={key: c[:, :PAPER_BUDGET] for key, c in data.curves.items()},
        measure="",
        learned_for=PAPER_BUDGET,
    )


def _cannot_judge(data: StudyData, number: int, claim: _Claim, single: bool) -> Verdict | None:
    """The verdict on a claim this study cannot measure, and why; None where it can."""
    missing, verdict = lacking(data, claim.needed), CANNOT_TELL
    if missing is None and single and claim.spread:
        missing = "the SD across runs needs two or more repetitions per robot"
    if missing is None and not data.learning and number not in FINAL_CLAIMS:
        missing = "it rests on the learning curves, which a replay does not give"
    if missing is None and _short(data, claim):
        missing, verdict = _short(data, claim), Outcome.CANNOT_TELL_BUDGET
    absent = [str(e) for e in claim.checkpoints if e not in data.evaluations]
    if missing is None and data.evaluations and absent:
        missing, verdict = (
            f"it reads checkpoint(s) {', '.join(absent)}; this study's runs have them at "
            f"{', '.join(map(str, data.evaluations))}",
            Outcome.CANNOT_TELL_CHECKPOINTS,
        )
    if missing is None:
        return None
    return Verdict(number, claim.claim, claim.where, "—", verdict, missing + ".")


def judge(
    data: StudyData, *, n_boot: int = 2000, seed: int = 0, claims: Sequence[int] | None = None
) -> list[Verdict]:
    """The verdicts on a study (module docstring for the rules): all eight, or ``claims``."""
    data = _at_paper_budget(data)
    rng = np.random.default_rng(seed)
    curves = Curves(data, n_boot, rng) if data.robots else None
    single = fewest_repetitions(data) < 2
    out = []
    for number, claim in enumerate(_CLAIMS, start=1):
        if claims is not None and number not in claims:
            continue
        unjudged = _cannot_judge(data, number, claim, single)
        if unjudged is not None:
            out.append(unjudged)
            continue
        measure = claim.measure
        if data.evaluations and claim.at_checkpoints is not None:
            measure = claim.at_checkpoints
        if claim.stream is None:
            found = measure(data, curves)
        else:
            own = rng if claim.stream == 0 else np.random.default_rng((seed, claim.stream))
            found = measure(data, curves, n_boot, own)
        verdict, why = found.verdict, found.why
        if single:  # every interval would be a point
            verdict = CANNOT_TELL
            why += " But one repetition per robot gives no interval, so it cannot be told yet."
        out.append(
            Verdict(number, claim.claim, claim.where, found.measured, verdict, why, found.figure)
        )
    return out


def preliminary(data: StudyData) -> str | None:
    """Why the verdicts on this study are preliminary, or None when it is the full study."""
    counts = repetition_counts(data)
    reps, most = min(counts, default=0), max(counts, default=0)
    short = []
    if len(data.robots) < PAPER_ROBOTS:
        short.append(f"{len(data.robots)} of {PAPER_ROBOTS} robots")
    if reps < 5:
        count = f"{reps} to {most}" if most > reps else f"{reps}"
        under = "under 5 on some" if most >= 5 else "under 5"
        short.append(f"{count} repetition{'s' if most != 1 else ''} a robot ({under})")
    if data.budget < PAPER_BUDGET:
        short.append(f"{data.budget} of {PAPER_BUDGET} evaluations")
    return ", ".join(short) if short else None


def without_diverging(
    data: StudyData, limit: float = DIVERGED_LIMIT
) -> tuple[StudyData, dict[str, float]]:
    """The study without the robots on which more than ``limit`` of some framework's
    evaluations diverged, and those robots with their largest diverged share.

    A diverged evaluation scores 0: it hides a gait, and to PPO it is a return of 0. Where
    that happens often, the integration, not the framework, shapes the result, so the
    report gives the verdicts both with and without such robots.
    """
    shares: dict[str, float] = {}
    for (f, r), count in data.diverged.items():
        runs = len(data.curves[f, r])
        share = count / (runs * data.budget) if runs else 0.0
        if share > limit:
            shares[r] = max(shares.get(r, 0.0), share)
    if not shares:
        return data, {}
    kept = replace(
        data,
        robots=[r for r in data.robots if r not in shares],
        left_out=[r for r in data.left_out if r not in shares],
        curves={k: v for k, v in data.curves.items() if k[1] not in shares},
        num_params={k: v for k, v in data.num_params.items() if k[1] not in shares},
        seconds={k: v for k, v in data.seconds.items() if k[1] not in shares},
        diverged={k: v for k, v in data.diverged.items() if k[1] not in shares},
    )
    return kept, shares
