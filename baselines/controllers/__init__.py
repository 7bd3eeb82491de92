"""Controllers: flat parameter vectors -> target angles, in plain numpy and torch.

They know nothing of MuJoCo or of optimisers: an optimiser proposes vectors of
``num_params`` values, a controller turns each into one target angle per hinge (rad).

- :class:`CpgController`: coupled oscillators, open loop (:mod:`.cpg`).
- :class:`AnnController` and its torch twin :class:`AnnNetwork`: a feed-forward net
  from hinge angles and the core's orientation (:mod:`.ann`).
- :class:`PeriodicController`: one sine wave per hinge, open loop (:mod:`.periodic`),
  the convergence benchmark's aggressive gaits.
"""

from baselines.controllers.ann import AnnController, AnnNetwork, AnnWeights, ObservationEncoder
from baselines.controllers.cpg import CpgController
from baselines.controllers.periodic import PeriodicController

__all__ = [
    "AnnController",
    "AnnNetwork",
    "AnnWeights",
    "CpgController",
    "ObservationEncoder",
    "PeriodicController",
]
