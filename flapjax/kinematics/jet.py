"""Wing angles given by their value, rate and acceleration at one instant (a second-order jet).

For surfaces whose angles come from states outside the vehicle — a wing's own
phase oscillator, a crank turning the stroke through its linkage — the
vector field is evaluated at ``t = 0`` with per-wing parameters
``(q, q̇, q̈)`` of the three angles ``q = (φ, θ, α)`` (rad, rad/s, rad/s²)::

    angles(s) = q + q̇ s + ½ q̈ s²,      frequency 1 Hz (so s = t),

whose value and exact first and second derivatives at ``s = 0`` are the given
jet.  The family owns no time dependence: whoever builds the parameters
(:mod:`flapjax.vehicles.split_cycle_mav.loop`) integrates the states behind
them.  An actuator on the surface still replaces its coordinate (a passive
pitch hinge), reading its parameters from entries after the nine.
"""

from __future__ import annotations

from typing import ClassVar

import jax
import jax.numpy as jnp

from flapjax.kinematics.base import AbstractKinematics

JET_SIZE = 9


def time_jet(fn, *moving):
    """``(f, ḟ, f̈)`` at ``τ = 0`` of ``fn(x₁(τ), …)``, each ``x(τ) = x + ẋτ + ½ẍτ²`` given as
    its jet ``(x, ẋ, ẍ)``: exact derivatives by nested ``jax.jvp`` (how the builder of a jet
    carries states and moving parameters through a function of them)."""
    def at(tau):
        return fn(*(x + dx * tau + 0.5 * ddx * tau * tau for x, dx, ddx in moving))

    zero, one = jnp.zeros(()), jnp.ones(())
    (f, df), (_, ddf) = jax.jvp(lambda x: jax.jvp(at, (x,), (one,)), (zero,), (one,))
    return f, df, ddf


def path_jet(fn, t):
    """``(f, ḟ, f̈)`` of a function of time ``fn(t)`` at ``t``: exact, by nested ``jax.jvp``."""
    t = jnp.asarray(t, float)
    one = jnp.ones_like(t)
    (f, df), (_, ddf) = jax.jvp(lambda s: jax.jvp(fn, (s,), (one,)), (t,), (one,))
    return f, df, ddf


class JetKinematics(AbstractKinematics):
    """``angles(s) = q + q̇ s + ½ q̈ s²`` from ``params[:9] = (q, q̇, q̈)``; 1 Hz."""

    param_names: ClassVar[tuple[str, ...]] = (
        "stroke", "deviation", "pitch", "stroke_rate", "deviation_rate", "pitch_rate",
        "stroke_acc", "deviation_acc", "pitch_acc",
    )
    tabulate_phase: ClassVar[bool] = False

    def angles(self, phase, params):
        q, dq, ddq = params[0:3], params[3:6], params[6:9]
        s = jnp.asarray(phase)[..., None]
        return jnp.moveaxis(q + dq * s + 0.5 * ddq * s * s, -1, 0)

    def frequency(self, params):
        return jnp.ones_like(params[0])
