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

Why the blade-element hover diverges where the lumped model's holds (measured with 6
strips; ``tests/test_unsteady.py``): the least-stable mode is real, +29.8 /s quasi-steady
and +20.6 /s with the unsteady strips (the lumped model's least stable: −0.12 ± 21.7i /s),
mostly rotation about blade 1's span (``omega_y``) with some ``omega_x``.

* The spin axis is the *intermediate* principal axis (``I_x > I_z > I_y``, the blade's
  span the thin axis: so are the body's ``inertia_b`` and the whole vehicle's
  :func:`~flapjax.vehicles.samara.preset.spinning_inertia`, the lumped model's ``J``), so a
  torque-free rigid body spinning at ``Ω*`` already diverges, at
  ``Ω* √((I_x − I_z)(I_z − I_y) / (I_x I_y))``: 10.9 /s for ``J``.
* The lumped model holds it with its rotational damping ``c`` (N·m·s), applied alike about
  ``x`` and ``y``: about the span it is ``c / J_y`` = 432 /s.  That isotropy is a rotor's,
  averaged over a revolution.  In the body frame of a single spinning blade, rotation about
  the span is the blade's own pitching, which only the pitch-rate aerodynamics resists:
  quasi-steady strips with the centre of pressure on the pitch axis give none (their
  divergence, 29.8 /s, is faster than the torque-free body's), and Theodorsen's pitch-rate
  moment and the ¾-chord downwash take 9 /s off it, not 30.
* :func:`lumped_span_damping` is ``c / J_y``; subtracted from the strips' ``omega_y``
  entry it leaves the largest real part at +0.67 /s (quasi-steady) and +0.46 /s (unsteady),
  within 1 /s of the lumped model's least-stable mode.

So the two models disagree in one physical assumption, the damping of the blade's
rotation about its own span; the strip model does not have it, and says the bare vehicle
needs its controller to hover.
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


def lumped_span_damping(n_strips: int = 20) -> float:
    """``c / J_y`` (1/s): the publication's lumped rotational damping about the blade's span,
    per unit of the spinning vehicle's inertia about it (module docstring)."""
    from flapjax.vehicles.samara.dynamics import flight_parameters
    from flapjax.vehicles.samara.preset import spinning_inertia
    from flapjax.vehicles.samara.preset import vehicle as samara_vehicle

    j = spinning_inertia().diagonal()
    prm = flight_parameters(samara_vehicle(n_strips), J=j)
    return float(prm.c) / float(j[1])


__all__ = ["HoverModes", "hover_modes", "lumped_modes", "lumped_span_damping", "reduced_field"]
