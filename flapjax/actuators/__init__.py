"""Actuators: parts with their own ODE states that drive one coordinate of a surface.

See :mod:`flapjax.actuators.base` for the interface; concrete parts:
:class:`~flapjax.actuators.hinge.PassiveHinge` (a torsional flexure, no drive),
:class:`~flapjax.actuators.second_order.SecondOrderActuator` (a second-order
filter of a sinusoidal command, e.g. a piezo stroke actuator);
:class:`~flapjax.actuators.four_bar.FourBar` (a crank-rocker: forward and inverse
kinematics, branch tracking, unwrapping) and
:class:`~flapjax.actuators.motor.MotorLinkage` (a DC motor and gear on it, the
feedback-linearising inner loop with a supply-voltage limit, the wing's load acting
back on the crank).
"""

from flapjax.actuators.base import COORDINATES, AbstractActuator, Load
from flapjax.actuators.four_bar import FourBar
from flapjax.actuators.hinge import PassiveHinge
from flapjax.actuators.motor import DCMotor, MotorLinkage, WingLoad
from flapjax.actuators.second_order import SecondOrderActuator

__all__ = ["COORDINATES", "AbstractActuator", "DCMotor", "FourBar", "Load", "MotorLinkage",
           "PassiveHinge", "SecondOrderActuator", "WingLoad"]
