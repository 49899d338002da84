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

A controller that observes more than the effective force names what it observes in an
``observes`` attribute, a tuple of names of `observations.OBSERVATIONS` (the node's effective
force, its structural neighbours' mean force or the force's Laplacian, its velocity, its
strain). It is then called with a mapping {name: (N, 3) array} holding each, and the rules
above hold for all of them together (permuting every array alike permutes the action). A
controller without ``observes`` (or with ``observes == ("effective_force",)``) is called with
the effective force array itself, as before.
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


def check_controller(controller, *, scale: "float | dict" = 1.0, n: int = 37, dt: float = 0.01,
                     seed: int = 0) -> None:
    """Raise ContractViolation with a plain reason if `controller` breaks the contract.

    `scale` is a typical observation magnitude (the checker probes from -2*scale to 2*scale): one
    number for every observation, or {observation name: number}.
    """
    from .observations import OBSERVATIONS, observes, single
    if not isinstance(controller, Controller):
        raise ContractViolation(f"{controller!r} has no 'name' attribute and 'act(observation, dt)' method")
    names = observes(controller)
    unknown = [k for k in names if k not in OBSERVATIONS]
    if unknown or len(set(names)) != len(names):
        raise ContractViolation(f"observes {names!r}: expected distinct names among {', '.join(OBSERVATIONS)}")
    rng = np.random.default_rng(seed)
    scales = {k: float(scale[k] if isinstance(scale, dict) else scale) for k in names}

    def draw(m):
        arrays = {k: rng.uniform(-2 * scales[k], 2 * scales[k], (m, 3)) for k in names}
        return arrays[names[0]] if single(names) else arrays

    def arrays_of(o):
        return [o] if single(names) else [o[k] for k in names]

    def permuted(o, perm):
        if single(names):
            return o.ravel()[perm].reshape(o.shape)
        return {k: a.ravel()[perm].reshape(a.shape) for k, a in o.items()}

    obs = draw(n)
    keep = [a.copy() for a in arrays_of(obs)]
    a1 = controller.act(obs, dt)
    if not all(np.array_equal(a, b) for a, b in zip(arrays_of(obs), keep)):
        raise ContractViolation("act() modified its observation argument")
    first = arrays_of(obs)[0]
    if not isinstance(a1, np.ndarray) or a1.shape != first.shape:
        raise ContractViolation(f"act() must return an array of shape {first.shape}, got "
                                f"{getattr(a1, 'shape', type(a1).__name__)}")
    if a1.dtype.kind != "f":
        raise ContractViolation(f"act() must return floats, got dtype {a1.dtype}")
    if not np.isfinite(a1).all():
        raise ContractViolation("act() returned non-finite values for finite observations")
    if any(a1 is a or np.shares_memory(a1, a) for a in arrays_of(obs)):
        raise ContractViolation("act() must return a new array, not a view of its argument")
    controller.act(draw(n), dt)  # something else in between
    a2 = controller.act(obs, dt)
    if not np.array_equal(a1, a2):
        raise ContractViolation("act() is not a function of its observation: the same observation gave "
                                "a different action after another call (hidden state?)")
    perm = rng.permutation(first.size)
    a3 = controller.act(permuted(obs, perm), dt)
    if not np.array_equal(a3.ravel(), a1.ravel()[perm]):
        raise ContractViolation("act() does not treat every node and component by the same rule")
    zero = controller.act(np.zeros((1, 3)) if single(names) else {k: np.zeros((1, 3)) for k in names}, dt)
    if zero.shape != (1, 3):
        raise ContractViolation("act() must accept any number of nodes")
