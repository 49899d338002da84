"""Controllers that satisfy `contract.Controller`."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class LinearController:
    """action = gain * observation. With gain dt^2/m the controlled step is symplectic Euler."""
    gain: float
    name: str = "linear"

    def act(self, observation: np.ndarray, dt: float) -> np.ndarray:
        return self.gain * np.asarray(observation, dtype=float)


@dataclass(frozen=True)
class FunctionController:
    """Wraps an elementwise map f (for example a fuzzy evaluator of one input and one
    output): action = output_scale * f(input_scale * observation)."""
    function: Callable[[np.ndarray], np.ndarray]
    input_scale: float = 1.0
    output_scale: float = 1.0
    name: str = "function"

    def act(self, observation: np.ndarray, dt: float) -> np.ndarray:
        obs = np.asarray(observation, dtype=float)
        out = np.asarray(self.function(self.input_scale * obs), dtype=float)
        return self.output_scale * out.reshape(obs.shape)
