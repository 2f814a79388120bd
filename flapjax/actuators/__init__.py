"""Actuators: parts with their own ODE states that drive one coordinate of a surface.

See :mod:`flapjax.actuators.base` for the interface; concrete parts:
:class:`~flapjax.actuators.hinge.PassiveHinge` (a torsional flexure, no drive),
:class:`~flapjax.actuators.second_order.SecondOrderActuator` (a second-order
filter of a sinusoidal command, e.g. a piezo stroke actuator).
"""

from flapjax.actuators.base import COORDINATES, AbstractActuator, Load
from flapjax.actuators.hinge import PassiveHinge
from flapjax.actuators.second_order import SecondOrderActuator

__all__ = ["COORDINATES", "AbstractActuator", "Load", "PassiveHinge", "SecondOrderActuator"]
