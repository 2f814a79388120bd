"""Free-flight dynamics: rigid body, wing inertia, the assembled vector field.

:mod:`~flapjax.dynamics.rigid_body` (state layout, quaternion kinematics, chart),
:mod:`~flapjax.dynamics.wings` (wing mass properties, body + wings Newton–Euler),
:mod:`~flapjax.dynamics.vehicle` (:class:`FlightDynamics`, the ``(t, y, u)`` field),
:mod:`~flapjax.dynamics.lagrangian` (the generic Lagrangian root body + children) and
:mod:`~flapjax.dynamics.articulated` (any vehicle as one; the forward mode).
"""

from flapjax.dynamics.vehicle import FlightDynamics, flight_dynamics

__all__ = ["FlightDynamics", "flight_dynamics"]
