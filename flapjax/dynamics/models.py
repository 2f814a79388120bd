"""The models a flight integrates, their state checks and the named views of saved states.

A model is a :class:`~flapjax.Vehicle` (:func:`as_model` makes it its
:class:`~flapjax.dynamics.FlightDynamics`, or the articulated Lagrangian body +
wings) or any callable ``model(t, y, u) -> ẏ``; :class:`StateAccess` names the
columns of saved states in the rigid-body layout of :mod:`flapjax.dynamics.rigid_body`.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from flapjax.dynamics import rigid_body as rb
from flapjax.dynamics.articulated import ArticulatedFlight
from flapjax.dynamics.vehicle import FlightDynamics
from flapjax.vehicle import Vehicle


def as_model(model, *, wing_inertia=True, aerodynamics=True, gravity=True):
    """A :class:`Vehicle` becomes its :class:`FlightDynamics`; other models pass through.

    A vehicle whose wing inertia is articulated (``wing_masses``, point masses that
    follow the wings) becomes the Lagrangian body + wings
    (:class:`~flapjax.dynamics.articulated.ArticulatedFlight`) when ``wing_inertia``.
    """
    if isinstance(model, Vehicle) and model.wing_masses is not None and wing_inertia:
        return ArticulatedFlight(model, bool(aerodynamics), bool(gravity))
    if isinstance(model, Vehicle):
        return FlightDynamics(model, bool(wing_inertia), bool(aerodynamics), bool(gravity))
    if not callable(model):
        raise ValueError(f"model must be a Vehicle or a callable (t, y, u) -> dy, got {model!r}")
    return model


def _expected_state(model) -> tuple[int | None, str]:
    """State size of ``model`` (None where it does not say) and what its entries are."""
    if isinstance(model, FlightDynamics):
        rigid = (f"{rb.RIGID_SIZE} rigid-body states (position 3, quaternion 4, velocity 3, "
                 "body rate 3)")
        n_z = model.n_z
        if n_z:
            rigid += f" then {n_z} actuator states ({', '.join(model.state_names[rb.RIGID_SIZE:])})"
        return model.size, f"the state of {model.vehicle.name} is {rigid}"
    names = getattr(model, "state_names", None)
    if names:
        return len(names), f"one entry per state of the model: {', '.join(names)}"
    return None, ""


def is_traced(x) -> bool:
    return any(isinstance(v, jax.core.Tracer) for v in jax.tree.leaves(x))


def check_state(model, x0, name: str = "x0"):
    """Validate an initial state of ``model``: its shape, and (when concrete) that it is finite."""
    size, what = _expected_state(model)
    if is_traced(x0):
        y = jnp.asarray(x0, dtype=float)
        if size is not None and y.shape != (size,):
            raise ValueError(f"{name} must have shape ({size},), got shape {y.shape}: {what}")
        return y
    try:
        y = np.asarray(x0, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of numbers, got {x0!r}") from None
    if size is not None and y.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got shape {y.shape}: {what}")
    if y.ndim != 1 or y.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D state vector, got shape {y.shape}")
    bad = np.flatnonzero(~np.isfinite(y))
    if bad.size:
        names = getattr(model, "state_names", None) or ()
        label = f" ({names[bad[0]]})" if bad[0] < len(names) else ""
        raise ValueError(f"{name} must be finite, got {name}[{bad[0]}]{label} = {y[bad[0]]}")
    return y


class StateAccess:
    """Named views of saved states ``y (n, n_y)`` in the rigid-body layout (position, quaternion,
    body velocity, body rate, then the wing states)."""

    def __getitem__(self, name: str):
        try:
            return self.y[..., self.state_names.index(name)]
        except ValueError:
            raise ValueError(
                f"unknown state {name!r}; valid states: {', '.join(self.state_names)}"
            ) from None

    @property
    def position_w(self):
        return self.y[..., rb.POSITION]

    @property
    def quat_wb(self):
        return self.y[..., rb.QUAT]

    @property
    def velocity_b(self):
        return self.y[..., rb.VELOCITY]

    @property
    def omega_b(self):
        return self.y[..., rb.OMEGA]

    @property
    def wing_states(self):
        return self.y[..., rb.RIGID_SIZE:]

    @property
    def euler_zyx(self):
        """``(yaw, pitch, roll)`` (rad, n × 3); positive pitch is nose-down."""
        return rb.euler_zyx(self.quat_wb)

    @property
    def final(self):
        return self.y[..., -1, :]
