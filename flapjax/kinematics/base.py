"""Wing kinematics: parameters and phase → wing angles, rates and orientation.

A family subclasses :class:`AbstractKinematics` and defines only
``angles(phase, params) -> (stroke φ, deviation θ, pitch α)`` in rad for one
wing (the left-wing convention of :mod:`flapjax.frames`), and
``frequency(params)`` in Hz.  ``phase = f t`` counts wingbeats (cycles, not
wrapped); ``phase`` may be an array, in which case the result has shape
``(3, *phase.shape)``.  ``params`` is the flat per-wing parameter vector named
by ``param_names``; a :class:`~flapjax.controls.ControlSpace` maps the
vehicle's control vector onto it.

Time derivatives are exact, from nested ``jax.jvp`` in phase
(``d/dt = f d/dphase``).  Evaluated on a concrete phase grid (the cycle-average
quadrature) under :func:`jax.ensure_compile_time_eval`, every function of the
phase alone — the sine and tanh waveforms — is computed once as a constant
table, and only the parameter-dependent arithmetic is traced.

``reversal_phases`` lists the phases in [0, 1) at which the stroke reverses for
every parameter value; the cycle average splits its quadrature there, where
quasi-steady forces (∝ |U| U) are not smooth.  A family whose reversals move
with its parameters (the split cycle) sets ``warps_phase``: its
``reversal_phases`` are then fixed phases of a *reference* phase ``u``, and
``sample_phases(u, params) -> (s, ds/du)`` maps a rule given in ``u`` to
wingbeat phases and weight factors (piecewise smooth in ``u``, differentiable
in the parameters), so the cycle average splits at the moving reversals.
``check_params`` validates concrete parameters at the API boundary.
"""

from __future__ import annotations

import abc
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp

from flapjax.frames import wing_rotation_sg_trig
from flapjax.text import index_of


class WingMotion(eqx.Module):
    """Orientation and motion of one wing relative to the body.

    ``R_sg`` maps wing into stroke-plane coordinates (the stroke plane is fixed
    to the body, ``R_bg = R_bs R_sg``); ``omega_g`` is the wing's angular
    velocity relative to the body and ``domega_g`` its time derivative, both in
    wing coordinates (rad/s, rad/s²).  (``dR_sg/dt = R_sg skew(omega_g)``.)

    Optional fields (``None``: the wing turns about its fixed hinge with its
    planform's chords and widths, as every family but the articulated segments
    does): ``translation_s``, ``velocity_s``, ``acceleration_s`` (m, m/s, m/s²)
    place the wing's reference point (the strips' span origin) relative to the
    hinge, in S, with its velocity and acceleration relative to the body;
    ``chord_scale`` and ``width_scale`` multiply the planform's chords and strip
    widths; ``alpha0`` (rad) is a zero-lift angle handed to the coefficient
    model (:meth:`flapjax.aero.coefficients.AbstractCoefficients.cambered`).
    """

    R_sg: jnp.ndarray
    omega_g: jnp.ndarray
    domega_g: jnp.ndarray
    translation_s: jnp.ndarray | None = None
    velocity_s: jnp.ndarray | None = None
    acceleration_s: jnp.ndarray | None = None
    chord_scale: jnp.ndarray | None = None
    width_scale: jnp.ndarray | None = None
    alpha0: jnp.ndarray | None = None


def relative_omega_g(angles, rates):
    """Wing angular velocity relative to the body, in G, for ``R_sg = Rz(-φ)Rx(θ)Ry(β)``.

    With ``β = -α - π/2``: ``Ω_g = (R_x R_y)ᵀ(-φ̇ e_z) + R_yᵀ(θ̇ e_x) - α̇ e_y``, i.e.
    ``(φ̇ cθ sβ + θ̇ cβ, -φ̇ sθ - α̇, -φ̇ cθ cβ + θ̇ sβ)``.
    """
    return relative_omega_g_trig(jnp.cos(angles), jnp.sin(angles), rates)


def relative_omega_g_trig(cos_a, sin_a, rates):
    """:func:`relative_omega_g` from ``cos`` and ``sin`` of the angles ``(φ, θ, α)``."""
    dphi, dtheta, dalpha = rates[0], rates[1], rates[2]
    c_t, s_t = cos_a[1], sin_a[1]
    c_b, s_b = -sin_a[2], -cos_a[2]  # cos, sin of β = -α - π/2
    return jnp.stack(
        [
            dphi * c_t * s_b + dtheta * c_b,
            -dphi * s_t - dalpha,
            -dphi * c_t * c_b + dtheta * s_b,
        ]
    )


def motion_from_angles(angles, rates, accelerations) -> WingMotion:
    """:class:`WingMotion` from ``(φ, θ, α)`` and their first and second time derivatives."""
    # one evaluation of the trigonometry, shared by R_sg, Ω and dΩ/dt (the barrier
    # keeps XLA from recomputing it inside every consumer)
    cos_a, sin_a = jax.lax.optimization_barrier((jnp.cos(angles), jnp.sin(angles)))
    w, dw = jax.jvp(relative_omega_g_trig, (cos_a, sin_a, rates),
                    (-sin_a * rates, cos_a * rates, accelerations))
    r_sg, w = jax.lax.optimization_barrier((wing_rotation_sg_trig(cos_a, sin_a), w))
    return WingMotion(r_sg, w, dw)


def phase_rates(fn, phase, frequency):
    """``(g, dg/dt, d²g/dt²)`` of ``g = fn(phase)`` by nested ``jax.jvp`` (``d/dt = f d/dphase``)."""

    def first(s):
        return jax.jvp(fn, (s,), (jnp.ones_like(s),))

    (a, da), (_, dda) = jax.jvp(first, (phase,), (jnp.ones_like(phase),))
    return a, frequency * da, frequency * frequency * dda


class AbstractKinematics(eqx.Module):
    param_names: ClassVar[tuple[str, ...]] = ()
    reversal_phases: ClassVar[tuple[float, ...] | None] = None
    # evaluate functions of the phase alone eagerly, as constant tables (see the module
    # docstring); a family whose angles come from an ODE solve turns this off
    tabulate_phase: ClassVar[bool] = True
    # the quadrature is built in a reference phase and mapped by sample_phases (see above)
    warps_phase: ClassVar[bool] = False
    # a frame and a moving reference point per strip (articulated segments); the aero model
    # then has no added-mass term (flapjax.aero.blade_element.segment_loads)
    articulated: ClassVar[bool] = False

    @abc.abstractmethod
    def angles(self, phase, params):
        """``jnp.stack([stroke, deviation, pitch])`` (rad) at ``phase = f t`` (cycles)."""

    @abc.abstractmethod
    def frequency(self, params):
        """Flapping frequency (Hz)."""

    def sample_phases(self, ref_phase, params):
        """Wingbeat phases and weight factors ``(s, ds/du)`` of reference phases ``u``.

        The identity for a family whose reversals do not move (``warps_phase`` False).
        """
        return ref_phase, 1.0

    def check_params(self, params, where: str = "kinematics") -> None:
        """Raise ``ValueError`` for concrete parameters the family cannot represent (none here)."""

    def period(self, params):
        return 1.0 / self.frequency(params)

    def index(self, name: str) -> int:
        return index_of(self.param_names, name, "kinematic parameter")

    def angle_rates(self, phase, params):
        """``(angles, d/dt angles, d²/dt² angles)`` at ``phase``, by nested ``jax.jvp``."""
        return phase_rates(lambda x: self.angles(x, params), phase, self.frequency(params))

    def motion(self, phase, params) -> WingMotion:
        """Wing orientation in S, relative angular velocity and its rate at ``phase``.

        For an array of phases every leaf gains a trailing sample axis.
        """
        return motion_from_angles(*self.angle_rates(phase, params))

    def motion_at_time(self, t, params) -> WingMotion:
        """:meth:`motion` at time ``t`` (s)."""
        return self.motion(t * self.frequency(params), params)
