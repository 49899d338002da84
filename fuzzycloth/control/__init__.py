"""The connection between a controller and the cloth plant.

`contract` states what a controller is and checks any implementation against it;
`controllers` has the linear controller and the adapter around a fuzzy evaluator;
`stepper` is the paper's step: accumulate the effective force (Eq. 9), ask the
controller for the displacement, move the nodes.
"""
from .contract import Controller, ContractViolation, ControllerError, check_controller
from .controllers import CurveController, FunctionController, LinearController, controller_from_evaluator
from .stepper import controlled_stepper

__all__ = ["Controller", "ContractViolation", "ControllerError", "check_controller", "CurveController",
           "FunctionController", "LinearController", "controlled_stepper", "controller_from_evaluator"]
