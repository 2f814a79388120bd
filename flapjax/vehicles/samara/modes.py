"""Hover modes of the blade-element spinning samara, beside the lumped model's.

At hover the spinning vehicle (:mod:`flapjax.vehicles.samara.spinning`) is a
relative equilibrium: in the body (craft) frame ``v = 0``, ``ω = (0, 0, Ω*)``,
while its attitude turns about the vertical.  As for the lumped model
(:func:`flapjax.vehicles.samara.dynamics.full_linearisation`) the linearisation
is taken on the time-invariant states

    x = (v_b, ω_b, g_b, z),   g_b = Rᵀ ẑ (the world's up seen in B),

``z`` the vehicle's further states (the unsteady strip states where the blade has
them, at their steady values at hover).  ``ġ_b = −ω × g_b``; the attitude that
the vector field needs is the smallest rotation taking ``g_b`` to ``ẑ`` (the
field depends on the attitude only through gravity; position and heading do
not enter).  ``A = jax.jacfwd`` of that field; one eigenvalue is 0 (the
constraint ``|g_b| = 1``).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax.dynamics import rigid_body as rb
from flapjax.dynamics.vehicle import FlightDynamics
from flapjax.vehicles.samara import spinning


class HoverModes(eqx.Module):
    """``eigenvalues`` (1/s, sorted by real part, largest first), the Jacobian ``A`` on
    ``state_names``, and the hover (:class:`~flapjax.vehicles.samara.spinning.SpinningHover`)."""

    eigenvalues: np.ndarray
    A: np.ndarray
    state_names: tuple[str, ...] = eqx.field(static=True)
    hover: spinning.SpinningHover

    @property
    def least_stable(self) -> complex:
        return complex(self.eigenvalues[0])


def _quat_from_up(g):
    """Unit quaternion ``q_wb`` of the smallest rotation with ``R g = ẑ`` (smooth near ``g = ẑ``)."""
    g = g / jnp.sqrt(g @ g)
    z = jnp.array([0.0, 0.0, 1.0])
    q = jnp.concatenate([jnp.stack([1.0 + g @ z]), jnp.cross(g, z)])
    return q / jnp.sqrt(q @ q)


def reduced_field(dyn: FlightDynamics, x, u):
    """The field on ``x = (v_b, ω_b, g_b, z)`` (module docstring)."""
    v, w, g, z = x[:3], x[3:6], x[6:9], x[9:]
    y = jnp.concatenate([jnp.zeros(3), _quat_from_up(g), v, w, z])
    f = dyn(0.0, y, u)
    return jnp.concatenate([f[rb.VELOCITY], f[rb.OMEGA], -jnp.cross(w, g), f[rb.RIGID_SIZE:]])


@eqx.filter_jit
def _jacobian(dyn, x0, u):
    return jax.jacfwd(lambda x: reduced_field(dyn, x, u))(x0)


def hover_modes(vehicle=None, *, hover: spinning.SpinningHover | None = None) -> HoverModes:
    """Eigenvalues of the spinning vehicle linearised at its hover (module docstring).

    ``vehicle``: :func:`~flapjax.vehicles.samara.spinning.spinning_vehicle` (default: the
    quasi-steady one); ``hover``: its :func:`~flapjax.vehicles.samara.spinning.spinning_hover`
    (solved here if not given).
    """
    v = spinning.spinning_vehicle() if vehicle is None else vehicle
    hover = spinning.spinning_hover(v) if hover is None else hover
    dyn = FlightDynamics(v)
    u = jnp.asarray([hover.thrust, 0.0])
    y = dyn.with_steady_aero(0.0, spinning.hover_state(hover.omega_z), u)
    x0 = jnp.concatenate([jnp.zeros(3), y[rb.OMEGA], jnp.array([0.0, 0.0, 1.0]),
                          y[rb.RIGID_SIZE:]])
    a = np.asarray(_jacobian(dyn, x0, u))
    ev = np.linalg.eigvals(a)
    ev = ev[np.lexsort((ev.imag, -ev.real))]
    names = (("v_x", "v_y", "v_z", "omega_x", "omega_y", "omega_z", "up_x", "up_y", "up_z")
             + dyn.state_names[rb.RIGID_SIZE:])
    return HoverModes(ev, a, names, hover)


def lumped_modes(n_strips: int = 20) -> np.ndarray:
    """Eigenvalues of the publication's lumped full model at hover (the same blade's BEMT
    coefficients and derivatives, component inertia), sorted like :func:`hover_modes`."""
    from flapjax.vehicles.samara.dynamics import flight_parameters, full_linearisation
    from flapjax.vehicles.samara.preset import spinning_inertia
    from flapjax.vehicles.samara.preset import vehicle as samara_vehicle

    prm = flight_parameters(samara_vehicle(n_strips), J=spinning_inertia().diagonal())
    ev = full_linearisation(prm)[1]
    return ev[np.lexsort((ev.imag, -ev.real))]


__all__ = ["HoverModes", "hover_modes", "lumped_modes", "reduced_field"]
