"""The connection between a controller and the cloth plant.

`contract` states what a controller is and checks any implementation against it;
`controllers` has the linear controller and the adapters around a fuzzy evaluator (its control
curve, its two-input grid table, or the evaluator itself); `observations` names what a
controller may observe of each node and computes it (`grid_step`: compiled, for a grid table);
`stepper` is the paper's step: accumulate the effective force (Eq. 9), ask the
controller for the displacement, move the nodes.
"""
from .contract import Controller, ContractViolation, ControllerError, check_controller
from .controllers import (CurveController, FunctionController, GridController, LinearController, ObservingController,
                          controller_from_evaluator, observing_controller)
from .stepper import controlled_stepper

__all__ = ["Controller", "ContractViolation", "ControllerError", "check_controller", "CurveController",
           "FunctionController", "GridController", "LinearController", "ObservingController", "controlled_stepper",
           "controller_from_evaluator", "observing_controller"]
