"""Feed-forward ANN controller: observation -> one target angle per hinge.

The paper's "ANN controller" (section "ANN controller"). With ``N`` hinges
and the observation ``obs = (q_t, q_{t-1}, q_{t-2}, quat)``: the hinge angles (rad) now
and one and two control steps ago (``N`` values each, newest first), then the core's
orientation quaternion ``(w, x, y, z)``, ``3N + 4`` values::

    h = tanh(W_h q + b_h)                      hinge encoder,       3N -> 32
    o = tanh(W_o quat + b_o)                   orientation encoder,  4 -> 32
    z = tanh(W_z [h, o] + b_z)                 hidden layer,        64 -> 32
    a = clip(W_a z + b_a, -1, 1)               head,                32 -> N, rad

It is deterministic. Flat parameter vector, the order of
``torch.nn.utils.parameters_to_vector(AnnNetwork(N).parameters())``; every weight is
torch's ``(out, in)`` matrix, row-major:

========================================  ==========  =====================
block                                     shape       values (paper widths)
========================================  ==========  =====================
``encoder.hinge_encoder.weight``          (32, 3N)    96 N
``encoder.hinge_encoder.bias``            (32,)       32
``encoder.orientation_encoder.weight``    (32, 4)     128
``encoder.orientation_encoder.bias``      (32,)       32
``encoder.hidden.weight``                 (32, 64)    2048
``encoder.hidden.bias``                   (32,)       32
``head.weight``                           (N, 32)     32 N
``head.bias``                             (N,)        N
========================================  ==========  =====================

``129 N + 2272`` values in all (gecko, 6 hinges: 3046). The paper prints 32 fewer: it
counts one bias vector too few.

:class:`AnnNetwork` is the torch module (for gradient-based use and as the reference of
the layout); :class:`AnnController` evaluates a whole population in numpy, unpacking
each flat vector into views once per episode (:meth:`AnnController.unpack`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal, NamedTuple

import numpy as np
import torch
from torch import nn

from baselines.controllers.cpg import check_params
from modbot_gym.env import observation_size, split_observation

if TYPE_CHECKING:
    from modbot_gym.body import Body

__all__ = [
    "HIDDEN_WIDTH",
    "HINGE_WIDTH",
    "ORIENTATION_WIDTH",
    "AnnController",
    "AnnNetwork",
    "AnnWeights",
    "ObservationEncoder",
]

#: The paper's layer widths, the default of every ANN encoder here and in the policies:
#: outputs of the hinge encoder, of the orientation encoder, and of the hidden layer.
HINGE_WIDTH = 32
ORIENTATION_WIDTH = 32
HIDDEN_WIDTH = 32


class ObservationEncoder(nn.Module):
    """The two-branch encoder of the ModBot observation: ``3N + 4`` -> ``hidden_width``.

    ``tanh(W_z [tanh(W_h q + b_h), tanh(W_o quat + b_o)] + b_z)``: the ANN controller's
    first three layers, and each of the DRL policy's two encoders (actor and critic).

    Args:
        num_hinges: ``N``; the input has ``3N + 4`` values.
        hinge_width: outputs of the hinge encoder (paper: 32).
        orientation_width: outputs of the orientation encoder (paper: 32).
        hidden_width: outputs of the hidden layer after the concatenation (paper: 32).
        dtype: ``torch.float64`` or ``torch.float32``.
        activation_fn: the nonlinearity after each layer (paper: tanh).
    """

    def __init__(
        self,
        num_hinges: int,
        hinge_width: int = HINGE_WIDTH,
        orientation_width: int = ORIENTATION_WIDTH,
        hidden_width: int = HIDDEN_WIDTH,
        dtype: torch.dtype = torch.float32,
        activation_fn: type[nn.Module] = nn.Tanh,
    ):
        super().__init__()
        if num_hinges < 1:
            raise ValueError(f"an encoder needs at least one hinge, got {num_hinges}")
        self.num_hinges = num_hinges
        self.output_width = hidden_width
        self.activation = activation_fn()
        # Registration order below is the flat-vector order; do not reorder.
        self.hinge_encoder = nn.Linear(3 * num_hinges, hinge_width, dtype=dtype)
        self.orientation_encoder = nn.Linear(4, orientation_width, dtype=dtype)
        self.hidden = nn.Linear(hinge_width + orientation_width, hidden_width, dtype=dtype)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """``(..., 3N + 4)`` observations -> ``(..., hidden_width)`` features."""
        angles, quaternion = split_observation(obs, self.num_hinges)
        h = self.activation(self.hinge_encoder(angles))
        o = self.activation(self.orientation_encoder(quaternion))
        return self.activation(self.hidden(torch.cat([h, o], dim=-1)))


class AnnNetwork(nn.Module):
    """The ANN controller as a torch module; its parameter order is the flat layout.

    An :class:`ObservationEncoder` and a linear head clipped to [-1, 1].

    Args:
        num_hinges: ``N``; the input has ``3N + 4`` values, the output ``N``.
        hinge_width, orientation_width, hidden_width: see :class:`ObservationEncoder`.
        dtype: ``torch.float64`` or ``torch.float32``.
    """

    def __init__(
        self,
        num_hinges: int,
        hinge_width: int = HINGE_WIDTH,
        orientation_width: int = ORIENTATION_WIDTH,
        hidden_width: int = HIDDEN_WIDTH,
        dtype: torch.dtype = torch.float64,
    ):
        super().__init__()
        if num_hinges < 1:
            raise ValueError(f"an ANN controller needs at least one hinge, got {num_hinges}")
        self.num_hinges = num_hinges
        self.encoder = ObservationEncoder(
            num_hinges, hinge_width, orientation_width, hidden_width, dtype=dtype
        )
        self.head = nn.Linear(hidden_width, num_hinges, dtype=dtype)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """``(..., 3N + 4)`` observations -> ``(..., N)`` target angles in [-1, 1] rad."""
        return torch.clamp(self.head(self.encoder(obs)), -1.0, 1.0)


class AnnWeights(NamedTuple):
    """One candidate's or a population's unpacked ANN parameters (views, no copies).

    Each field has the torch shape, with a leading population axis ``B`` when unpacked
    from ``(B, P)``: e.g. ``hinge_encoder_weight`` is ``(32, 3N)`` or ``(B, 32, 3N)``.
    """

    hinge_encoder_weight: np.ndarray
    hinge_encoder_bias: np.ndarray
    orientation_encoder_weight: np.ndarray
    orientation_encoder_bias: np.ndarray
    hidden_weight: np.ndarray
    hidden_bias: np.ndarray
    head_weight: np.ndarray
    head_bias: np.ndarray


class AnnController:
    """The ANN controller over flat parameter vectors, in numpy, for whole populations.

    Args:
        num_hinges: ``N``.
        hinge_width, orientation_width, hidden_width: the layer widths of
            :class:`AnnNetwork` (paper: 32 each).
    """

    open_loop: Literal[False] = False

    def __init__(
        self,
        num_hinges: int,
        hinge_width: int = HINGE_WIDTH,
        orientation_width: int = ORIENTATION_WIDTH,
        hidden_width: int = HIDDEN_WIDTH,
    ):
        self.num_hinges = num_hinges
        self.widths = {
            "hinge_width": hinge_width,
            "orientation_width": orientation_width,
            "hidden_width": hidden_width,
        }
        # The layout is read off the torch module, so the two cannot disagree.
        reference = AnnNetwork(num_hinges, **self.widths)
        self._blocks: list[tuple[slice, tuple[int, ...]]] = []
        start = 0
        for param in reference.parameters():
            self._blocks.append((slice(start, start + param.numel()), tuple(param.shape)))
            start += param.numel()
        self.num_params = start

    @classmethod
    def from_body(cls, body: Body, **kwargs) -> AnnController:
        """The ANN controller for a body's hinges; ``kwargs`` set the layer widths."""
        return cls(body.num_hinges, **kwargs)

    @property
    def obs_size(self) -> int:
        """``3N + 4``: three steps of hinge angles, then the core quaternion."""
        return observation_size(self.num_hinges)

    def network(
        self, params: np.ndarray | None = None, dtype: torch.dtype = torch.float64
    ) -> AnnNetwork:
        """A torch :class:`AnnNetwork` of the same widths, loaded with ``params`` if given."""
        net = AnnNetwork(self.num_hinges, **self.widths, dtype=dtype)
        if params is not None:
            vector = torch.as_tensor(self._check_params(params), dtype=dtype)
            if vector.ndim != 1:
                raise ValueError("network() takes one parameter vector, not a population")
            nn.utils.vector_to_parameters(vector, net.parameters())
        return net

    def _check_params(self, params: np.ndarray) -> np.ndarray:
        return check_params(params, self.num_params)

    def unpack(self, params: np.ndarray) -> AnnWeights:
        """Views of the weight matrices and biases of ``(P,)`` or ``(B, P)`` parameters.

        Unpack once per episode and call :meth:`forward` at every control step.
        """
        params = self._check_params(params)
        batch = params.shape[:-1]
        return AnnWeights(*(params[..., s].reshape(*batch, *shape) for s, shape in self._blocks))

    def forward(self, weights: AnnWeights, obs: np.ndarray) -> np.ndarray:
        """Target angles (rad, in [-1, 1]) for observations ``(3N + 4,)`` or ``(B, 3N + 4)``.

        Weights of one candidate apply to every observation of a batch; weights of a
        population of ``B`` apply one candidate to each of ``B`` observations. The
        output is ``(N,)`` or ``(B, N)``.
        """
        obs = np.asarray(obs, dtype=float)
        if obs.shape[-1] != self.obs_size:
            raise ValueError(f"obs must end in {self.obs_size} values, got {obs.shape}")
        angles, quaternion = split_observation(obs, self.num_hinges)
        h = np.tanh(_linear(weights.hinge_encoder_weight, weights.hinge_encoder_bias, angles))
        o = np.tanh(
            _linear(
                weights.orientation_encoder_weight, weights.orientation_encoder_bias, quaternion
            )
        )
        z = np.tanh(
            _linear(weights.hidden_weight, weights.hidden_bias, np.concatenate([h, o], axis=-1))
        )
        return np.clip(_linear(weights.head_weight, weights.head_bias, z), -1.0, 1.0)

    def sample_initial_population(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """``(size, P)`` parameter vectors drawn from U(-1, 1), the paper's initial population."""
        return rng.uniform(-1.0, 1.0, (size, self.num_params))


def _linear(weight: np.ndarray, bias: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``weight @ x + bias`` over the trailing axes, broadcasting any leading batch axis."""
    return np.matmul(weight, x[..., None])[..., 0] + bias
