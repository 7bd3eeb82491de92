"""The judges of claims 5 to 8, on the robots' final speeds: the robots where each
framework is significantly best (5), the spread across repetitions (6), the trend with
controller parameters (7) and ANN+RevDE as best overall (8). Each returns a
:class:`~baselines.study.verdicts.rules.Measurement`.

Somewhat over 400 lines: the four judges read the same per-robot final speeds and
significance tests, and claim 8 re-reads claims 5 and 6's parts, so they stay together.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from itertools import combinations

import numpy as np
from scipy import stats as scipy_stats

from baselines.study import stats
from baselines.study.data import (
    ALPHA,
    StudyData,
    robot_tests,
    significantly_best,
)
from baselines.study.verdicts.rules import (
    ABOUT,
    ANN,
    CANNOT_TELL,
    CPG,
    CURVES_ONLY,
    DOES_NOT_HOLD,
    HOLDS,
    PAPER_ROBOTS,
    PPO,
    SHORT,
    Curves,
    Measurement,
    Outcome,
    ahead,
    ci,
    combine,
    counts_by_robot,
    label,
    reach,
    repetition_counts,
    shown_evaluations,
)


def _wins(data: StudyData) -> tuple[dict[str, int], dict[str, int], dict[str, list[str]]]:
    """Per framework: robots where it is significantly best, best in the means, and which."""
    _, best = robot_tests(data)
    significant = dict.fromkeys(data.frameworks, 0)
    in_means = dict.fromkeys(data.frameworks, 0)
    which: dict[str, list[str]] = {f: [] for f in data.frameworks}
    for robot in data.robots:
        top = max(data.frameworks, key=lambda f: data.efficacy(f, robot))
        in_means[top] += 1
        if best[robot] is not None:
            significant[best[robot]] += 1
            which[best[robot]].append(robot)
    return significant, in_means, which


def _win_intervals(
    data: StudyData, n_boot: int, rng: np.random.Generator
) -> dict[str, tuple[int, int]]:
    """Per framework, the 95% interval of its count of robots where it is significantly
    best: each robot's runs of each framework resampled (as for the other intervals), the
    robot tested again (:func:`~baselines.study.significance.significantly_best`) and the robots
    counted, ``n_boot`` times.

    A resample repeats some runs and drops others, so two frameworks whose runs overlap by
    one can come apart in it, and a count near the edge of significance moves: the
    interval says how much the count rests on which runs happened, not what 20
    repetitions would give.
    """
    counts = np.zeros((n_boot, len(data.frameworks)), int)
    for robot in data.robots:
        finals = {}
        for f in data.frameworks:
            runs = data.final(f, robot)
            finals[f] = runs[rng.integers(0, len(runs), size=(n_boot, len(runs)))]
        best = np.array(significantly_best(finals)[-1], dtype=object)
        for j, f in enumerate(data.frameworks):
            counts[:, j] += best == f
    low, high = np.percentile(counts, [2.5, 97.5], axis=0, method="inverted_cdf")
    return {f: (int(low[j]), int(high[j])) for j, f in enumerate(data.frameworks)}


def _count_part(
    interval: tuple[int, int], at_least: int, at_most: int, in_means: int, behind: bool
) -> Outcome:
    """The verdict on "significantly best on at_least to at_most robots" from the count's
    interval: holds inside, does not hold above; below, does not hold only where more
    repetitions could not lift it (best in the means on fewer robots than at_least, or
    ``behind`` another framework), else cannot tell."""
    low, high = interval
    if at_least <= low and high <= at_most:
        return HOLDS
    if low > at_most or (high < at_least and (in_means < at_least or behind)):
        return DOES_NOT_HOLD
    return CANNOT_TELL


def claim_5(data: StudyData, c: Curves, n_boot: int, rng: np.random.Generator) -> Measurement:
    n = len(data.robots)
    significant, in_means, which = _wins(data)
    interval = _win_intervals(data, n_boot, rng)
    ann_needs = math.ceil((1 - ABOUT) * 16 * n / PAPER_ROBOTS)
    ppo_range = (round(2 * n / PAPER_ROBOTS), round(4 * n / PAPER_ROBOTS))
    reps = sorted(set(repetition_counts(data)))
    measured = (
        f"Of {n} robots ({'/'.join(map(str, reps))} repetition{'s' if reps != [1] else ''} "
        "each), significantly best: "
        + ", ".join(
            f"{label(f)} {significant[f]} [{interval[f][0]}, {interval[f][1]}]"
            + (f" ({', '.join(which[f])})" if which[f] else "")
            for f in data.frameworks
        )
        + "; best in the means: "
        + ", ".join(f"{label(f)} {in_means[f]}" for f in data.frameworks)
        + f". Intervals: {n_boot} resamples of the runs within each robot and framework, "
        "each recounted."
    )
    behind = any(interval[f][0] > interval[ANN][1] for f in data.frameworks if f != ANN)
    ann = _count_part(interval[ANN], ann_needs, n, in_means[ANN], behind)
    ppo = _count_part(interval[PPO], *ppo_range, in_means[PPO], False)
    why = (
        f"Each count's interval must lie in the paper's range: {label(ANN)} significantly "
        f"best on at least {ann_needs} (16 of 20, less 25%): {ann}; {label(PPO)} on "
        f"{ppo_range[0]} to {ppo_range[1]} (3 of 20 ± 1): {ppo}. Above the range it does "
        "not hold; below it, only where the framework is best in the means on too few "
        f"robots (or, for {label(ANN)}, behind another framework's interval), since "
        "elsewhere more repetitions could lift it (cannot tell); the paper had 20 "
        "repetitions per robot."
    ) + _out_of_reach(data, "this verdict rests on the best in the means until")
    figure = ", ".join(
        f"{SHORT[f]} {significant[f]} [{interval[f][0]}, {interval[f][1]}]" for f in (ANN, PPO)
    )
    return Measurement(measured, combine([ann, ppo]), why, f"{figure} of {n} robots")


def _out_of_reach(data: StudyData, then: str) -> str:
    """Why no framework can be significantly best on some robots at their repetitions,
    and ``then`` what follows where that holds of every robot; "" where none is out of
    reach.

    The smallest two-sided p of a Mann–Whitney U test of n runs against m is
    2 / C(n + m, n); to be best a framework must win all its tests on the robot, the
    first after Holm's factor (the robot's pairwise tests,
    :func:`~baselines.study.significance.robot_tests`). A study part-way through its last
    repetition has robots on either side.
    """
    holm = math.comb(len(data.frameworks), 2)

    def smallest(n: int, m: int) -> float:
        return 2 / math.comb(n + m, n)

    counts = counts_by_robot(data)
    out = [
        r
        for r, robot_counts in counts.items()
        if all(holm * smallest(n, m) >= ALPHA for n, m in combinations(robot_counts, 2))
    ]
    if not out:
        return ""
    repetitions = min(min(counts[r]) for r in out)
    need = next(n for n in range(repetitions, 100) if holm * smallest(n, n) < ALPHA)
    plural = "s" if repetitions != 1 else ""
    test = (
        f"a U test of {repetitions} runs against {repetitions} gives p ≥ "
        f"{smallest(repetitions, repetitions):.2g}, "
        f"{min(1.0, holm * smallest(repetitions, repetitions)):.2g} after Holm"
    )
    if len(out) < len(data.robots):
        return (
            f" On {len(out)} of the {len(data.robots)} robots ({repetitions} repetition"
            f"{plural} a framework) no framework can be significantly best yet: {test}; "
            f"there none counts as significantly best before {need} repetitions."
        )
    return (
        f" At {repetitions} repetition{plural} a framework no robot can be significantly "
        f"best: {test}, so {then} {need} repetitions."
    )


def _signed_rank(x: np.ndarray, y: np.ndarray) -> float:
    """Two-sided Wilcoxon signed-rank p of paired x − y (1 where every pair is equal)."""
    if np.all(x == y):
        return 1.0
    return float(scipy_stats.wilcoxon(x, y).pvalue)


def _spreads(data: StudyData) -> dict[str, dict[str, np.ndarray]]:
    """Claim 6's two spreads of each robot's final speeds across repetitions, per measure
    and framework (robots in ``data.robots`` order): "SD" (cm/s) and "CV" (the SD over the
    robot's mean), the CV left out (empty) where some robot's mean is not above 0."""
    sd = {
        f: np.array([np.std(data.final(f, r), ddof=1) for r in data.robots])
        for f in data.frameworks
    }
    means = {f: np.array([data.efficacy(f, r) for r in data.robots]) for f in data.frameworks}
    if min(m.min() for m in means.values()) <= 0:
        return {"SD": sd, "CV": {}}
    return {"SD": sd, "CV": {f: sd[f] / means[f] for f in data.frameworks}}


def _lowest(spread: dict[str, np.ndarray]) -> tuple[list[float], list[Outcome], int]:
    """Whether CPG+RevDE's spread is lower than each other framework's over robots: the
    signed-rank p of each (Holm over the two), each's verdict, and on how many robots
    CPG+RevDE's is the lowest."""
    mine = spread[CPG]
    others = [f for f in spread if f != CPG]
    pvalues = stats.holm([_signed_rank(mine, spread[f]) for f in others])
    parts = []
    for f, p in zip(others, pvalues):
        lower = np.median(mine - spread[f]) < 0
        parts.append(HOLDS if p < ALPHA and lower else DOES_NOT_HOLD if p < ALPHA else CANNOT_TELL)
    narrowest = sum(all(mine[i] < spread[f][i] for f in others) for i in range(len(mine)))
    return list(pvalues), parts, narrowest


def _scale_effect(sd: Outcome, cv: Outcome) -> str:
    """Whether the SD's verdict on claim 6 is a scale effect, from it and the CV's."""
    if sd == HOLDS and cv == HOLDS:
        return (
            f"It holds on the CV too, so 'holds' is no scale effect: {label(CPG)} is "
            "steadier for its speed as well."
        )
    if sd == HOLDS and cv == DOES_NOT_HOLD:
        return (
            "It holds on the SD and the reverse holds on the CV, so 'holds' is a scale "
            f"effect: {label(CPG)}'s runs spread less in cm/s because they are slower, and "
            "for its speed they spread more."
        )
    if sd == HOLDS:
        return (
            "It holds on the SD, and the CV cannot tell, so 'holds' may be a scale effect of "
            f"{label(CPG)}'s slower speeds."
        )
    if cv == HOLDS:
        return f"It holds on the CV only: {label(CPG)} is steadier for its speed, not in cm/s."
    word = "cannot be told" if cv == CANNOT_TELL else cv
    return f"On the CV it {word}{' either' if cv == sd else ''}."


def claim_6(data: StudyData, c: Curves) -> Measurement:
    others = [f for f in data.frameworks if f != CPG]
    shown, found, figure = [], {}, {}
    for measure, spread in _spreads(data).items():
        if not spread:
            shown.append(f"{measure}: undefined (a robot's mean is not above 0)")
            found[measure], figure[measure] = CANNOT_TELL, f"{measure} undefined"
            continue
        pvalues, parts, narrowest = _lowest(spread)
        digits = 2 if measure == "SD" else 3
        medians = ", ".join(f"{label(f)} {np.median(spread[f]):.{digits}f}" for f in spread)
        shown.append(
            f"{measure}: {medians}; {label(CPG)} the lowest on {narrowest} of "
            f"{len(data.robots)} robots; signed-rank p (Holm) against "
            + ", ".join(f"{label(f)} {p:.2g}" for f, p in zip(others, pvalues))
            + f" ({', '.join(parts)})"
        )
        found[measure] = combine(parts)
        figure[measure] = f"{measure} signed-rank p (Holm) " + ", ".join(
            f"vs {SHORT[f]} {p:.2g}" for f, p in zip(others, pvalues)
        )
    measured = (
        f"Spread of the {data.measure} across repetitions, per robot, median over robots: "
        "the SD (cm/s) and the CV (the SD over the robot's mean). " + ". ".join(shown) + "."
    )
    why = (
        f"{label(CPG)}'s spread must be significantly lower than each other framework's "
        f"over robots: on the SD {found['SD']}, on the CV {found['CV']}. The SD "
        "decides, as the paper's claim and its bands are absolute (± 1.96 SE, equal "
        "repetitions, so proportional to the SD). " + _scale_effect(found["SD"], found["CV"])
    )
    return Measurement(measured, found["SD"], why, figure["SD"])


def claim_7(data: StudyData, c: Curves) -> Measurement:
    parts, shown, figure = [], [], []
    for f, sign in ((ANN, -1), (PPO, -1), (CPG, +1)):
        x = np.array([data.num_params[f, r] for r in data.robots], float)
        y = np.array([data.efficacy(f, r) for r in data.robots])
        if len(x) < 3 or np.ptp(x) == 0:
            parts.append(CANNOT_TELL)
            shown.append(f"{label(f)}: too few robots for a slope")
            figure.append(f"{SHORT[f]} no slope")
            continue
        fit = scipy_stats.linregress(x, y)
        claimed = np.sign(fit.slope) == sign
        parts.append(CANNOT_TELL if fit.pvalue >= ALPHA else HOLDS if claimed else DOES_NOT_HOLD)
        shown.append(
            f"{label(f)} slope {fit.slope:.3g} cm/s per parameter, r {fit.rvalue:.2f}, "
            f"p {fit.pvalue:.2g}"
        )
        figure.append(f"{SHORT[f]} {fit.slope:.3g} (p {fit.pvalue:.2g})")
    measured = (
        f"Least-squares line of efficacy against controller parameters over "
        f"{len(data.robots)} robots: " + "; ".join(shown) + "."
    )
    why = (
        "Each slope must have the claimed sign at p < 0.05 (falling, falling, rising): "
        f"{', '.join(parts)}. The parameter count grows with the hinge count, so a slope "
        "here is also a slope in body size."
    )
    return Measurement(measured, combine(parts), why, "slopes " + ", ".join(figure))


def _reaches_within(
    data: StudyData, c: Curves, others: Sequence[str]
) -> tuple[list[Outcome], list[str]]:
    """Claim 8's efficiency: whether ANN+RevDE's curve reaches each of ``others``' final
    level within the budget in 97.5% of resamples; the verdicts, and what was found. A
    curve at checkpoints (``data.evaluations``) is within the budget where it is at its
    last checkpoint, so the rule reads it unchanged; it shows the checkpoints."""
    parts, shown = [], []
    for f in others:
        point = reach(c.point[ANN], np.array([c.point[f][-1]]), data.budget)[0]
        boot = reach(c.boot[ANN], c.boot[f][:, -1], data.budget)
        high = np.percentile(boot, 97.5, method="inverted_cdf")
        parts.append(
            DOES_NOT_HOLD if point > data.budget else HOLDS if high <= data.budget else CANNOT_TELL
        )
        if data.evaluations:
            shown.append(
                f"reaches {label(f)}'s final level by checkpoint "
                f"{_checkpoint(data.evaluations, point)} "
                f"(95% by {_checkpoint(data.evaluations, high)})"
            )
            continue
        shown.append(
            f"reaches {label(f)}'s final level after {shown_evaluations(point, data.budget)} "
            f"(95% up to {shown_evaluations(high, data.budget)})"
        )
    return parts, shown


def _checkpoint(evaluations: Sequence[int], reached: float) -> str:
    """The checkpoint of a column (from 1) that :func:`reach` found, "> the last" where
    none reached."""
    k = int(reached)
    return str(evaluations[k - 1]) if k <= len(evaluations) else f"> {evaluations[-1]}"


def _robust_across_bodies(data: StudyData, others: Sequence[str]) -> tuple[Outcome, str]:
    """Claim 8's robustness: whether ANN+RevDE is significantly best on more robots than
    any of ``others``, and what was found (with the CV of efficacy, shown only)."""
    significant, _, _ = _wins(data)
    rivals = max(significant[f] for f in others)
    if significant[ANN] > rivals:
        robust = HOLDS
    elif rivals > 0 and rivals >= significant[ANN]:
        robust = DOES_NOT_HOLD
    else:
        robust = CANNOT_TELL
    cv = {}
    for f in data.frameworks:
        values = np.array([data.efficacy(f, r) for r in data.robots])
        cv[f] = np.std(values, ddof=1) / values.mean() if len(values) > 1 else float("nan")
    shown = (
        "significantly best on "
        + ", ".join(f"{label(f)} {significant[f]}" for f in data.frameworks)
        + " robots; CV of efficacy across robots "
        + ", ".join(f"{label(f)} {cv[f]:.2f}" for f in data.frameworks)
    )
    return robust, shown


def claim_8(data: StudyData, c: Curves, n_boot: int, rng: np.random.Generator) -> Measurement:
    others = [f for f in data.frameworks if f != ANN]
    final = {f: [data.final(f, r) for r in data.robots] for f in data.frameworks}
    efficacy, shown = [], []
    for f in others:
        point, low, high = stats.probability_of_improvement(final[ANN], final[f], n_boot, rng)
        efficacy.append(ahead(low - 0.5, high - 0.5))
        shown.append(f"P({label(ANN)} > {label(f)}) {ci(point, low, high)}")
    efficiency, reached = _reaches_within(data, c, others) if data.learning else ([], [])
    robust, robust_shown = _robust_across_bodies(data, others)
    shown += [*reached, robust_shown]
    measured = "; ".join(shown) + "."
    parts = [combine(efficacy)]
    rules = [f"Efficacy (every P({label(ANN)} > other) interval above 0.5): {parts[-1]}"]
    if data.learning:
        parts.append(combine(efficiency))
        rules.append(
            f"efficiency ({label(ANN)} reaches every other framework's final level within "
            f"the budget in 97.5% of resamples): {parts[-1]}"
        )
    parts.append(robust)
    figure = [f"efficacy {parts[0]}", f"efficiency {parts[1] if data.learning else CURVES_ONLY}"]
    figure.append(f"robustness {robust}")
    rules.append(
        "robustness across bodies in the paper's sense (significantly best on more robots "
        f"than any other): {robust}"
    )
    why = (
        "; ".join(rules)
        + ". The CV is shown, not judged: the paper does not use it."
        + _out_of_reach(data, "the robustness part cannot be told before")
        + (
            ""
            if data.learning
            else " Efficiency needs the learning curves, so this verdict is on the efficacy "
            "and robustness parts only."
        )
    )
    return Measurement(measured, combine(parts), why, ", ".join(figure))
