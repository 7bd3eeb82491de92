"""Central pattern generator (CPG): one linear oscillator per hinge, open loop.

The paper's "CPG controller" (its section of that name). Hinge ``i`` has two
neurons ``x_i`` and ``y_i``; hinges at tree distance <= 2 are coupled through their
``x`` neurons with antisymmetric weights::

    dx_i/dt =  w_i * y_i + sum_j w_ij * x_j        (w_ji = -w_ij)
    dy_i/dt = -w_i * x_i

In matrix form ``ds/dt = A s`` with the state ``s = (x_0 .. x_{N-1}, y_0 .. y_{N-1})``::

    A = [[ W,  D],      W: N x N antisymmetric coupling, W[i, j] = w_ij (i < j)
         [-D,  0]]      D: diag(w_0 .. w_{N-1})

``A`` is itself antisymmetric, so ``sum_i x_i^2 + y_i^2`` is conserved and the exact
propagator ``expm(A dt)`` is a rotation. The target angle of hinge ``i`` is
``tanh(x_i)`` rad, in (-1, 1).

Flat parameter vector, ``N + len(pairs)`` values (spider: 8 + 10 = 18):

=================  ==============================================================
index              meaning
=================  ==============================================================
``0 .. N-1``       ``w_i``, the intrinsic frequency of hinge ``i`` (rad/s), in hinge order
``N .. N+M-1``     ``w_ij``, one per pair ``(i, j)`` in the order of ``pairs`` (1/s)
=================  ==============================================================

Integration over one control period ``dt`` (default 0.2 s):

- ``"expm"`` (default): the exact propagator ``expm(A dt)``. The system is linear, so
  nothing is gained by approximating it, and the amplitude of every oscillator stays
  what the initial state gives it, whatever the frequencies.
- ``"rk4"``: one classical Runge-Kutta step of ``dt``, as in the paper's published code.
  On a linear system that step is exactly ``T4(A dt) = I + hA + (hA)^2/2 + (hA)^3/6 +
  (hA)^4/24``, ``h = dt``. It is close to ``expm`` for ``|w| dt << 1``, but the amplitude
  drifts: per period a mode of angular frequency ``w`` is scaled by
  ``sqrt(1 - (w dt)^6/72 + (w dt)^8/576)``, a decay below ``w dt = 2 sqrt(2)`` (14 rad/s
  at 0.2 s) and a growth above it.

Both are one ``2N x 2N`` matrix per candidate, so a whole population's targets for an
episode cost one batched matrix function and ``num_steps`` batched matrix-vector products.

The published code also differs in its initial state (pi/4 instead of sqrt(2)/2) and its
output (``clip(x, -1, 1)`` instead of ``tanh(x)``); both are constructor arguments.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Literal

import numpy as np
import scipy.linalg

from modbot_gym.task import CONTROL_PERIOD

if TYPE_CHECKING:
    from modbot_gym.body import Body

__all__ = ["AS_RUN", "CpgController"]

Integrator = Literal["expm", "rk4"]
Output = Literal["tanh", "clip"]

#: The CPG as the paper's published code ran it, as :class:`CpgController` arguments: one
#: RK4 step per control period, every neuron starting at pi/4, targets clip(x, -1, 1).
AS_RUN = {"integrator": "rk4", "initial_state": math.pi / 4, "output": "clip"}


def check_params(params: np.ndarray, num_params: int) -> np.ndarray:
    """``params`` as floats, checked to be one vector (P,) or a population (B, P)."""
    params = np.asarray(params, dtype=float)
    if params.ndim not in (1, 2) or params.shape[-1] != num_params:
        raise ValueError(
            f"params must have shape ({num_params},) or (B, {num_params}), got {params.shape}"
        )
    return params


class CpgController:
    """Coupled linear oscillators whose ``x`` neurons give the hinges' target angles.

    Open loop (``open_loop = True``): the targets depend on time only, never on what
    the robot senses, so a whole episode's targets can be computed up front.

    Every method takes one parameter vector ``(P,)`` or a population ``(B, P)``; the
    outputs then have no batch axis or a leading ``B`` axis.

    Args:
        num_hinges: ``N``, the number of oscillators (one per hinge, in hinge order).
        pairs: the coupled hinge index pairs ``(i, j)``, ``i != j``, each at most once;
            the order fixes the order of the ``w_ij`` in the parameter vector.
        control_period: seconds advanced per control step (0.2 s = 5 Hz).
        integrator: ``"expm"`` (exact) or ``"rk4"`` (one RK4 step per period, the
            paper's code); see the module docstring.
        initial_state: the value of every ``x_i`` and ``y_i`` at t = 0. The default
            sqrt(2)/2 gives an isolated oscillator amplitude 1 (the paper's text); the
            published code used pi/4.
        output: ``"tanh"`` (target = tanh(x), the paper's text) or ``"clip"``
            (target = clip(x, -1, 1), the published code). Targets are in rad.
    """

    open_loop: Literal[True] = True

    def __init__(
        self,
        num_hinges: int,
        pairs: Sequence[tuple[int, int]],
        control_period: float = CONTROL_PERIOD,
        integrator: Integrator = "expm",
        initial_state: float = math.sqrt(2) / 2,
        output: Output = "tanh",
    ):
        if num_hinges < 1:
            raise ValueError(f"a CPG needs at least one hinge, got num_hinges={num_hinges}")
        pairs = tuple((int(i), int(j)) for i, j in pairs)
        for i, j in pairs:
            if not (0 <= i < num_hinges and 0 <= j < num_hinges) or i == j:
                raise ValueError(
                    f"pair {(i, j)} is not two different hinges of 0..{num_hinges - 1}"
                )
        if len({frozenset(p) for p in pairs}) != len(pairs):
            raise ValueError(f"a hinge pair appears twice in {pairs}")
        if not control_period > 0:
            raise ValueError(f"control_period must be > 0 s, got {control_period}")
        if integrator not in ("expm", "rk4"):
            raise ValueError(f"integrator must be 'expm' or 'rk4', got {integrator!r}")
        if output not in ("tanh", "clip"):
            raise ValueError(f"output must be 'tanh' or 'clip', got {output!r}")
        self.num_hinges = num_hinges
        self.pairs = pairs
        self.control_period = float(control_period)
        self.integrator: Integrator = integrator
        self.initial_value = float(initial_state)
        self.output: Output = output

        # Where each parameter goes in A, and with which sign: the x_i -> y_i and
        # y_i -> x_i entries of each oscillator, then both entries of each coupling.
        n, hinge = num_hinges, np.arange(num_hinges)
        first = np.array([i for i, _ in pairs], dtype=int)
        second = np.array([j for _, j in pairs], dtype=int)
        coupling = n + np.arange(len(pairs))
        self._rows = np.concatenate([hinge, n + hinge, first, second])
        self._cols = np.concatenate([n + hinge, hinge, second, first])
        self._param_index = np.concatenate([hinge, hinge, coupling, coupling])
        self._signs = np.repeat([1.0, -1.0, 1.0, -1.0], [n, n, len(pairs), len(pairs)])

    @classmethod
    def from_body(cls, body: Body, max_distance: int = 2, **kwargs) -> CpgController:
        """The CPG of a body: its hinges, coupled when at most ``max_distance`` hops apart.

        ``kwargs`` go to the constructor (``control_period``, ``integrator``, ...).
        """
        return cls(body.num_hinges, body.neighbour_pairs(max_distance), **kwargs)

    @property
    def num_params(self) -> int:
        """``N + len(pairs)``: the frequencies ``w_i``, then the couplings ``w_ij``."""
        return self.num_hinges + len(self.pairs)

    @property
    def state_size(self) -> int:
        """``2N``: the ``x`` neurons, then the ``y`` neurons."""
        return 2 * self.num_hinges

    def _check_params(self, params: np.ndarray) -> np.ndarray:
        return check_params(params, self.num_params)

    def initial_state(self, batch: int | None = None) -> np.ndarray:
        """The state at t = 0: ``(2N,)``, or ``(batch, 2N)``; x then y, all equal."""
        shape = (self.state_size,) if batch is None else (batch, self.state_size)
        return np.full(shape, self.initial_value)

    def system_matrix(self, params: np.ndarray) -> np.ndarray:
        """``A`` of ``ds/dt = A s``, in 1/s: ``(2N, 2N)`` or ``(B, 2N, 2N)``.

        ``A[i, N+i] = w_i``, ``A[N+i, i] = -w_i``, ``A[i, j] = w_ij``, ``A[j, i] = -w_ij``.
        """
        params = self._check_params(params)
        a = np.zeros((*params.shape[:-1], self.state_size, self.state_size))
        a[..., self._rows, self._cols] = params[..., self._param_index] * self._signs
        return a

    def transition(self, params: np.ndarray) -> np.ndarray:
        """The propagator of one control period: ``s(t + dt) = transition @ s(t)``.

        ``(2N, 2N)`` or ``(B, 2N, 2N)``: ``expm(A dt)``, or the RK4 step matrix.
        """
        h = self.system_matrix(params) * self.control_period
        if self.integrator == "expm":
            return scipy.linalg.expm(h)
        # One classical RK4 step of s' = A s is s + (k1 + 2 k2 + 2 k3 + k4) h / 6 with
        # k1 = A s, k2 = A (s + h k1 / 2), ...; expanded, that is this Horner form of
        # the degree-4 Taylor polynomial of exp(hA).
        eye = np.eye(self.state_size)
        step = eye + h / 4
        for k in (3, 2, 1):
            step = eye + (h @ step) / k
        return step

    def advance(self, transition: np.ndarray, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One control step with a precomputed propagator: ``(targets, next state)``.

        The targets (rad) are those of the current ``state``; the returned state is one
        period later. Shapes broadcast: ``(B, 2N, 2N)`` with ``(B, 2N)`` or ``(2N,)``.
        """
        state = np.asarray(state, dtype=float)
        if state.shape[-1] != self.state_size:
            raise ValueError(f"state must end in {self.state_size} values, got {state.shape}")
        next_state = np.matmul(transition, state[..., None])[..., 0]
        return self._output(state[..., : self.num_hinges]), next_state

    def step(self, params: np.ndarray, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``advance(transition(params), state)``; use :meth:`advance` in a loop."""
        return self.advance(self.transition(params), state)

    def targets(self, params: np.ndarray, num_steps: int) -> np.ndarray:
        """The whole open-loop episode: target angles (rad) from the initial state.

        ``targets[..., t, i] = out(x_i(t * dt))`` for ``t = 0 .. num_steps - 1``, so
        ``targets[..., 0, :]`` is ``tanh(sqrt(2)/2)`` for the default settings.
        Shape ``(num_steps, N)`` or ``(B, num_steps, N)``.
        """
        params = self._check_params(params)
        batch = params.shape[:-1]
        transition = self.transition(params)
        x = np.empty((num_steps, *batch, self.num_hinges))
        state = self.initial_state(*batch)
        for t in range(num_steps):
            x[t] = state[..., : self.num_hinges]
            state = np.matmul(transition, state[..., None])[..., 0]
        return np.moveaxis(self._output(x), 0, -2)

    def _output(self, x: np.ndarray) -> np.ndarray:
        return np.tanh(x) if self.output == "tanh" else np.clip(x, -1.0, 1.0)

    def sample_initial_population(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """``(size, P)`` parameter vectors drawn from N(0, 1), the paper's initial population."""
        return rng.standard_normal((size, self.num_params))
