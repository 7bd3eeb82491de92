"""Black-box optimisers as ask/tell over plain numpy arrays; all of them maximise fitness.

They know nothing of robots, controllers or simulators: ``ask()`` gives candidates as an
array of shape (n, dim), the caller evaluates them, and ``tell(candidates, fitness)`` hands
back one fitness per candidate (-inf for a failed one). ``state_dict()`` and
``load_state_dict()`` save and restore the whole state, so that a run continues identically.
"""

from __future__ import annotations

from baselines.optimisers.base import Optimiser, validate_tell
from baselines.optimisers.cmaes import CMAESOptimiser
from baselines.optimisers.revde import RevDEOptimiser, revde_children

__all__ = [
    "CMAESOptimiser",
    "Optimiser",
    "RevDEOptimiser",
    "revde_children",
    "validate_tell",
]
