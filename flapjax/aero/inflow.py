"""Momentum-theory induced velocity for revolving wings (blade-element momentum theory).

Each strip of a rotor blade sweeps an annulus of radius ``r`` and width ``Δr``.
Axial momentum theory (Glauert; Leishman, *Principles of Helicopter
Aerodynamics*, ch. 3) balances the thrust of the annulus against the momentum
flux through it::

    N_b dT_blade(v_i) = 4π ρ r Δr |V_c + v_i| v_i,

with ``N_b`` blades, ``V_c`` the climb speed of the hub along the rotor axis
``z_s`` (m/s, positive up) and ``v_i`` the induced air velocity at the disc,
positive along ``−z_s`` (downwash).  ``dT_blade`` is the blade element's
translational lift and drag resolved on ``z_s``, evaluated with the strip's
velocity relative to the air ``U + v_i z_s`` (rotational and added-mass forces
vanish for a steadily revolving blade and are left out of the balance).

The balance is written for the rotor *state*, not the instantaneous strip:
the strip velocity in it is the pure revolution ``Ω_s e_z × r ŷ_span`` plus
the hub's axial velocity, ``Ω_s`` the wing's total angular velocity about
``z_s``.  This is the annulus-uniform inflow of classical BEMT; in-plane body
velocities and tilting rates change it only at second order (their
first-order effect averages out around the annulus), so derivatives of the
averaged wrench at hover with respect to them see the inflow frozen, as the
quasi-steady uniform-inflow model prescribes.  No tip-loss factor.  Valid in
hover and axial climb (not in the vortex-ring state of descent).

The root of each annulus is found by a bracketed (safeguarded) Newton
iteration written with :mod:`jax.lax`, ``jax.vmap``-ed over the strips, and
differentiated implicitly through :func:`jax.lax.custom_root` (derivatives
from the implicit function theorem, for ``jvp`` and ``vjp`` alike).  The
bracket safeguard is why this is not an optimistix root find: optimistix's
Newton only clips to bounds, and the momentum term ``|V_c + v| v`` has a kink.
After the iterations the balance is re-evaluated: :meth:`MomentumInflow.solution`
reports each annulus's relative residual ``|g(v)| / |g(0)|`` and its
:class:`~flapjax.status.Status`; with ``throw=True`` (default) a residual
above ``tol`` raises inside the trace of any average that uses the inflow.
Units: SI (m/s, m, kg/m³).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from flapjax import status as st
from flapjax.aero.blade_element import _strip_translational, safe_norm2
from flapjax.status import Status

INFLOW = "BEMT inflow (momentum balance of the rotor annuli, MomentumInflow)"
INFLOW_ADVICE = ("raise MomentumInflow.iterations, or check that the rotor is in hover or climb "
                 "(momentum theory does not hold in the vortex-ring state of descent)")


def _safe_div(a, b):
    ok = b != 0
    return jnp.where(ok, a / jnp.where(ok, b, 1.0), 0.0)


def bracketed_newton(g, g0, width, iterations: int):
    """Root of a scalar ``g`` with ``g(0) = g0``: Newton kept inside a sign-change bracket.

    The bracket is ``[0, width]`` for ``g0 > 0`` and ``[-width, 0]`` otherwise;
    a Newton step leaving the bracket is replaced by bisection.
    """
    pos = g0 > 0
    a = jnp.where(pos, 0.0, -width)  # g(a) ≥ 0 side
    b = jnp.where(pos, width, 0.0)  # g(b) ≤ 0 side
    v = 0.5 * (a + b)

    def step(_, state):
        v, a, b = state
        gv, dg = jax.jvp(g, (v,), (jnp.ones_like(v),))
        a = jnp.where(gv > 0, v, a)
        b = jnp.where(gv > 0, b, v)
        newton = v - _safe_div(gv, dg)
        lo, hi = jnp.minimum(a, b), jnp.maximum(a, b)
        inside = (newton > lo) & (newton < hi) & (dg != 0)
        return jnp.where(inside, newton, 0.5 * (a + b)), a, b

    v, _, _ = jax.lax.fori_loop(0, iterations, step, (v, a, b))
    return v


class MomentumInflow(eqx.Module):
    """Annulus momentum-theory inflow; ``n_blades`` blades share each annulus.

    ``tol``: on the relative residual ``|g(v)| / |g(0)|`` of each annulus;
    ``throw``: an annulus that misses it fails the result (a guard,
    :func:`flapjax.status.guard`: NaN, and an error naming the residual from a
    concrete average); ``False``: the inflow as it is.
    """

    n_blades: int = eqx.field(static=True, default=2)
    iterations: int = eqx.field(static=True, default=60)
    tol: float = eqx.field(static=True, default=1e-9)
    throw: bool = eqx.field(static=True, default=True)

    def residual(self, v, aero, z_g, axial, r, c, u_c0, u_n0):
        """Scaled annulus balance ``(N_b dT − dT_momentum) / (ρ Δr)`` (N/m per kg/m³)."""
        u_c, u_n = u_c0 + v * z_g[0], u_n0 + v * z_g[2]
        f_c, f_n, _ = _strip_translational(aero, u_c, u_n, safe_norm2(u_c, u_n))
        thrust = 0.5 * c * (z_g[0] * f_c + z_g[2] * f_n)
        flux = jnp.abs(axial + v)
        return self.n_blades * thrust - 4.0 * jnp.pi * r * flux * v

    def annulus(self, aero, z_g, axial, r, c, u_c0, u_n0):
        """Induced velocity (m/s, along ``−z_s``) of one annulus; implicit derivatives."""
        return self.annulus_solution(aero, z_g, axial, r, c, u_c0, u_n0)[0]

    def annulus_solution(self, aero, z_g, axial, r, c, u_c0, u_n0):
        """``(v, relative residual |g(v)| / |g(0)|, thrust positive)`` of one annulus."""
        g = lambda v: self.residual(v, aero, z_g, axial, r, c, u_c0, u_n0)
        g0 = g(jnp.zeros_like(r))
        # with the thrust held at g0 the momentum term alone bounds the root
        width = jnp.sqrt(jnp.abs(g0) / (4.0 * jnp.pi * r)) + jnp.abs(axial)

        def solve(f, _guess):
            return bracketed_newton(f, jax.lax.stop_gradient(g0),
                                    jax.lax.stop_gradient(width), self.iterations)

        def tangent_solve(lin, y):
            return _safe_div(y, lin(jnp.ones_like(y)))

        v = jax.lax.custom_root(g, jnp.zeros_like(r), solve, tangent_solve)
        g0s = jax.lax.stop_gradient(g0)
        rel = _safe_div(jnp.abs(g(jax.lax.stop_gradient(v))), jnp.abs(g0s))
        res = jnp.where(g0s == 0, jnp.abs(g(jax.lax.stop_gradient(v))), rel)
        return v, res, g0s > 0

    def rotor_state(self, R_sg, omega_g, hinge_v_s):
        """``(spin Ω_s (rad/s) about z_s, hub climb speed (m/s), z_s in G, e_z × span in G)``."""
        spin = (R_sg @ omega_g)[2]
        span_s = R_sg[:, 1]
        tangential_s = jnp.stack([-span_s[1], span_s[0], 0.0 * span_s[0]])  # e_z × span
        return spin, hinge_v_s[2], R_sg[2, :], R_sg.T @ tangential_s

    def _annuli(self, wing, aero, R_sg, omega_g, hinge_v_s):
        spin, axial, z_g, t_g = self.rotor_state(R_sg, omega_g, hinge_v_s)
        u_c0 = wing.r * spin * t_g[0] + axial * z_g[0]
        u_n0 = wing.r * spin * t_g[2] + axial * z_g[2]
        one = jax.vmap(self.annulus_solution, in_axes=(None, None, None, 0, 0, 0, 0))
        return one(aero, z_g, axial, wing.r, wing.chord, u_c0, u_n0)

    def solution(self, wing, aero, R_sg, omega_g, hinge_v_s):
        """``(v (n,) m/s, relative residual (n,), status (n,))`` per strip; never raises.

        The balance is judged on every annulus; :meth:`induced_velocity` raises
        only for annuli with positive thrust, the hover/climb regime where
        momentum theory holds (a preset rejects non-positive rotor thrust itself).
        """
        v, residual, _ = self._annuli(wing, aero, R_sg, omega_g, hinge_v_s)
        status = st.first(Status.successful, (~jnp.isfinite(residual), Status.nonfinite),
                          (residual > self.tol, Status.max_steps_reached))
        return v, residual, status

    def induced_velocity(self, wing, aero, R_sg, omega_g, hinge_v_s):
        """Per-strip induced velocity (n,) m/s along ``−z_s``.

        ``omega_g``: the wing's total angular velocity in G; ``hinge_v_s``: the
        hinge (hub) velocity in S.  With ``throw`` a strip whose momentum
        balance misses ``tol`` raises (module docstring).
        """
        v, residual, lifting = self._annuli(wing, aero, R_sg, omega_g, hinge_v_s)
        if self.throw:
            v = st.guard_residual(v, jnp.where(lifting, residual, 0.0), self.tol, INFLOW,
                                  INFLOW_ADVICE)
        return v


class ForwardFlightInflow(eqx.Module):
    """Uniform momentum-theory downwash of a wing pair in forward flight (Glauert).

    The wake is a stream tube through the disc of the span, area ``disc_area``
    (m², ``π b²/4``), that carries the required lift ``lift`` (N, the weight in
    level flight) at the flight speed ``V = |v_hinge|`` (the body's own motion at
    the hinge, not the flapping): ``L = 2 ρ A v_i sqrt(V² + v_i²)``, so

        v_i² = 2 k² / (V² + sqrt(V⁴ + 4 k²)),   k = L / (2 ρ A),

    (the form without cancellation at high speed; ``v_i = sqrt(k)`` in hover,
    ``≈ k / V`` in fast flight).  Every strip gets the same ``v_i`` along
    ``−z_s``; uniform over the span and the wingbeat (a cycle-mean wake).
    """

    lift: float
    disc_area: float

    def induced_velocity(self, wing, aero, R_sg, omega_g, hinge_v_s):
        del R_sg, omega_g
        v2 = hinge_v_s[0] ** 2 + hinge_v_s[1] ** 2 + hinge_v_s[2] ** 2
        k = self.lift / (2.0 * aero.rho * self.disc_area)
        v_i = jnp.sqrt(2.0 * k * k / (v2 + jnp.sqrt(v2 * v2 + 4.0 * k * k)))
        return v_i + 0.0 * wing.r
