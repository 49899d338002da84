"""The controller contract, and `check_controller`, which runs any implementation against it.

A controller maps an *observation* to an *action*, both float arrays of shape (N, 3):
the observation is the effective force of every node and component (the paper's Eq. 9),
the action is the displacement of every node and component in this step. A controller:

* is called as ``controller.act(observation, dt)`` and returns a new array of the same
  shape, finite wherever the observation is finite;
* keeps no state between calls (the same observation gives the same action, whatever
  came before) and does not modify its argument;
* treats components independently and identically (the paper applies one rule base to
  x, y and z separately): acting on a permuted array gives the permuted action.
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Controller(Protocol):
    name: str

    def act(self, observation: np.ndarray, dt: float) -> np.ndarray:  # pragma: no cover - protocol
        ...


class ContractViolation(AssertionError):
    pass


class ControllerError(RuntimeError):
    """A controller refused an observation (for example one outside its input universe with
    `out_of_range: error`). The run that meets it stops and records it as its failure.
    A controller refuses by raising `fuzzycloth.errors.RefusedInput`; any other exception it
    raises is a bug in it and propagates unchanged (it is not reported as a refusal)."""


def check_controller(controller, *, scale: float = 1.0, n: int = 37, dt: float = 0.01, seed: int = 0) -> None:
    """Raise ContractViolation with a plain reason if `controller` breaks the contract.

    `scale` is a typical observation magnitude (the checker probes from -2*scale to 2*scale).
    """
    if not isinstance(controller, Controller):
        raise ContractViolation(f"{controller!r} has no 'name' attribute and 'act(observation, dt)' method")
    rng = np.random.default_rng(seed)
    obs = rng.uniform(-2 * scale, 2 * scale, (n, 3))
    keep = obs.copy()
    a1 = controller.act(obs, dt)
    if not np.array_equal(obs, keep):
        raise ContractViolation("act() modified its observation argument")
    if not isinstance(a1, np.ndarray) or a1.shape != obs.shape:
        raise ContractViolation(f"act() must return an array of shape {obs.shape}, got "
                                f"{getattr(a1, 'shape', type(a1).__name__)}")
    if a1.dtype.kind != "f":
        raise ContractViolation(f"act() must return floats, got dtype {a1.dtype}")
    if not np.isfinite(a1).all():
        raise ContractViolation("act() returned non-finite values for finite observations")
    if a1 is obs or np.shares_memory(a1, obs):
        raise ContractViolation("act() must return a new array, not a view of its argument")
    controller.act(rng.uniform(-2 * scale, 2 * scale, (n, 3)), dt)  # something else in between
    a2 = controller.act(obs, dt)
    if not np.array_equal(a1, a2):
        raise ContractViolation("act() is not a function of its observation: the same observation gave "
                                "a different action after another call (hidden state?)")
    perm = rng.permutation(obs.size)
    a3 = controller.act(obs.ravel()[perm].reshape(obs.shape), dt)
    if not np.array_equal(a3.ravel(), a1.ravel()[perm]):
        raise ContractViolation("act() does not treat every node and component by the same rule")
    zero = controller.act(np.zeros((1, 3)), dt)
    if zero.shape != (1, 3):
        raise ContractViolation("act() must accept any number of nodes")
