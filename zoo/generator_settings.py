"""The settings of a suite generator run (:mod:`zoo.generate`), checked when made.

:class:`GeneratorSettings` is both the library's argument of
:func:`zoo.evolution.evolve` and the command line of ``python -m zoo.generate``: its
fields are the flags, one to one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Real

from modbot_gym.body import MAX_MODULES as MAX_BODY_MODULES
from modbot_gym.cli import (
    FieldError,
    check_physics,
    integer,
    integrator_option,
    option,
    physics_option,
    timestep_option,
)
from modbot_gym.task import CONTROL_FREQUENCY
from zoo.descriptors import MAX_MODULES

__all__ = ["BOUNDS", "MAX_SPEED_STEPS", "GeneratorSettings", "SettingsError"]

#: The longest speed test, control steps (an hour): a bound, so that a typo is an error.
MAX_SPEED_STEPS = 18_000


class SettingsError(FieldError):
    """Settings that no run can satisfy (more distinct bodies than ``max_modules`` allow)."""


#: The least and the largest value of each integer setting. The largest are bounds on
#: the memory and time a run can take (a novelty of 100 000 bodies is a 100 000 x 100 000
#: distance matrix, 80 GB), so that a typo fails here and not after hours.
BOUNDS = {
    "population": (2, 20_000),
    "generations": (0, 100_000),
    "select": (1, 20_000),
    "seed": (0, 2**32 - 1),
    "offspring": (1, 20_000),
    "max_modules": (2, MAX_BODY_MODULES),  # modbot_gym's MAX_MODULES
    "random_cpgs": (1, 1_000),
    "neighbours": (1, 20_000),
    "archive_add": (0, 20_000),
    "archive_size": (0, 100_000),
}


@dataclass(frozen=True)
class GeneratorSettings:
    """Every setting of a generator run, checked when made; the command line's flags are
    made from these fields, one to one.

    Attributes:
        population: bodies in the population (mu).
        generations: generations after the initial population.
        select: bodies of the suite, chosen from the final population.
        seed: seeds the evolution and, separately, the random CPGs of the speed test.
        offspring: new distinct bodies per generation (lambda).
        max_modules: most modules of a body, core included; also the denominator of
            the ``size`` descriptor.
        physics: a preset of :data:`modbot_gym.model.PHYSICS_PRESETS`.
        speed_seconds: length of the speed test's episode, s (whole control steps of 0.2 s).
        random_cpgs: K, random CPG controllers per body; the speed is the best of them.
        speed_limit: speeds above this, cm/s, count as a blown-up simulation (0).
        viable_fraction: the fastest share of the final population the suite is chosen from.
        neighbours: k of the k-nearest-neighbour novelty.
        archive_add: most novel offspring added to the archive per generation.
        archive_size: most descriptor vectors the archive keeps (the newest).
        crossover: chance that a child is a crossover of two parents before its mutation.
        timestep, integrator: overrides of the preset's integration (None: the preset's).

    Raises:
        FieldError: a setting out of its range, named.
    """

    population: int = option(500, help="bodies in the population, mu (default %(default)s)")
    generations: int = option(10, help="generations after the initial one (default %(default)s)")
    select: int = option(15, help="bodies in the suite (default %(default)s)")
    seed: int = option(0, help="seeds the evolution and the random CPGs (default %(default)s)")
    offspring: int = option(100, help="new bodies per generation, lambda (default %(default)s)")
    max_modules: int = option(
        MAX_MODULES, help="most modules a body has, core included (default %(default)s)"
    )
    physics: str = physics_option()
    speed_seconds: float = option(5.0, help="speed-test episode, s (default %(default)s)")
    random_cpgs: int = option(
        3, help="K: the speed is the best of K random CPGs (default %(default)s)"
    )
    speed_limit: float = option(
        100.0, help="faster than this, cm/s, counts as blown up (default %(default)s)"
    )
    viable_fraction: float = option(
        0.5,
        help="choose the suite from this fastest share of the population (default %(default)s)",
    )
    neighbours: int = option(15, help="k of the novelty (default %(default)s)")
    archive_add: int = option(
        10, help="most novel offspring archived per generation (default %(default)s)"
    )
    archive_size: int = option(500, help="most bodies the archive keeps (default %(default)s)")
    crossover: float = option(
        0.5, help="chance of a crossover before the mutation (default %(default)s)"
    )
    timestep: float | None = timestep_option()
    integrator: str | None = integrator_option()

    def __post_init__(self) -> None:
        for name, (least, most) in BOUNDS.items():
            integer(name, getattr(self, name), least, most + 1)
        for name in ("speed_seconds", "speed_limit", "viable_fraction", "crossover"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
                raise FieldError(f"{{{name}}} must be a finite number, got {value!r}", name)
        if self.select > self.population:
            raise FieldError(
                f"{{select}} {self.select} is larger than {{population}} {self.population}",
                "select",
                "population",
            )
        if not 0.0 < self.viable_fraction <= 1.0:
            raise FieldError(
                f"{{viable_fraction}} must be in (0, 1], got {self.viable_fraction}",
                "viable_fraction",
            )
        if self.select > self.viable:
            raise FieldError(
                f"{{select}} {self.select} is more than the {self.viable} fastest bodies it is "
                f"chosen from ({{viable_fraction}} {self.viable_fraction} of {{population}} "
                f"{self.population})",
                "select",
                "viable_fraction",
                "population",
            )
        check_physics(self.physics, self.timestep, self.integrator)
        steps = self.speed_seconds * CONTROL_FREQUENCY
        if not (1 <= steps <= MAX_SPEED_STEPS and abs(steps - round(steps)) < 1e-9):
            raise FieldError(
                f"{{speed_seconds}} must be a positive multiple of {1 / CONTROL_FREQUENCY} s, "
                f"at most {MAX_SPEED_STEPS / CONTROL_FREQUENCY:.0f} s, got {self.speed_seconds}",
                "speed_seconds",
            )
        if not self.speed_limit > 0:
            raise FieldError(
                f"{{speed_limit}} must be > 0 cm/s, got {self.speed_limit}", "speed_limit"
            )
        if not 0.0 <= self.crossover <= 1.0:
            raise FieldError(f"{{crossover}} must be in [0, 1], got {self.crossover}", "crossover")

    @property
    def speed_steps(self) -> int:
        """Control steps of the speed test's episode."""
        return round(self.speed_seconds * CONTROL_FREQUENCY)

    @property
    def viable(self) -> int:
        """Bodies of the final population that the suite is chosen from (the fastest)."""
        return math.ceil(self.viable_fraction * self.population)
