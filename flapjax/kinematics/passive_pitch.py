"""Passive wing pitch: harmonic stroke and deviation, feathering on a torsional hinge.

Per-wing parameters (rad, Hz), phase ``s = f t``::

    φ = φ_amp sin(2πs) + φ₀,     θ = θ_amp cos(4πs) + θ₀,

and the feathering angle ``α`` (left-wing convention of :mod:`flapjax.frames`) is
a degree of freedom of the wing about its span axis ``y_g``, with a linear
torsional spring of stiffness ``k`` (N·m/rad) about the rest angle ``α₀`` and a
viscous damper ``c`` (N·m·s/rad).  With the body held still, Euler's equation of
the wing about its hinge, ``J Ω̇ + Ω × J Ω = M``, projected on the pitch axis
(``∂Ω/∂α̇ = −e_y``) gives (cf. Whitney & Wood 2010 for the RoboBee's passive
hinge; Ishihara et al. 2009 for insects)::

    J_yy α̈ = [J Ω̇₀ + Ω × J Ω]_y − M_aero,y − k (α − α₀) − c α̇,

``Ω̇₀`` the wing's angular acceleration with ``α̈ = 0``, ``J`` its inertia about
the hinge in G (:func:`flapjax.dynamics.wings.wing_mass_properties`) and
``M_aero,y`` the blade-element moment about the span axis (body at rest).  The
wing's own weight is neglected beside the inertial and aerodynamic moments.
Added-mass forces, if switched on, use ``Ω̇₀`` (explicit in α̈).

The states ``z = (α, α̇)`` (rad, rad/s) are ODE states
(``state_field``/``motion_from_state``, used by the free-flight vector field);
for everything that asks only for angles at a phase — cycle averages,
effectiveness, trims — :meth:`PassivePitchKinematics.angles` evaluates the
tethered periodic steady state, found by Newton shooting and differentiated by
the implicit function theorem (:func:`flapjax.analysis.periodic.periodic_steady_state`).
"""

from __future__ import annotations

from typing import ClassVar

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import optimistix as optx

from flapjax.aero.blade_element import AeroModel, factorised_forces
from flapjax.geometry.planform import Wing
from flapjax.kinematics.base import AbstractKinematics, WingMotion, motion_from_angles
from flapjax.status import error_if_residual

STEADY_TOL = 1e-9  # on the closure residual max |z(T) − z(0)| of the steady state (rad, rad/s)
STEADY_STATE = "wing-pitch steady state (passive-pitch shooting, PassivePitchKinematics.steady_state)"
STEADY_ADVICE = ("every cycle average, effectiveness and trim of this vehicle uses it: check the "
                 "hinge stiffness/damping and the kinematics, or raise newton_steps")


def check_steady_state(z0, residual, tol):
    """``z0`` unchanged, or an in-trace error naming the wing-pitch steady state and the residual."""
    return error_if_residual(z0, residual, tol, STEADY_STATE, STEADY_ADVICE)


class PassivePitchKinematics(AbstractKinematics):
    """Prescribed stroke and deviation; feathering on a torsional spring (module docstring)."""

    wing: Wing
    aero: AeroModel
    inertia_g: jnp.ndarray  # (3, 3) wing inertia about the hinge, G, kg·m²
    stiffness: jnp.ndarray  # N·m/rad
    damping: jnp.ndarray  # N·m·s/rad
    steps: int = eqx.field(static=True, default=128)  # RK steps per period (steady state)
    newton_steps: int = eqx.field(static=True, default=40)  # shooting iterations (steady state)
    tol: float = eqx.field(static=True, default=STEADY_TOL)  # on max |z(T) − z(0)| (SI)

    param_names: ClassVar[tuple[str, ...]] = (
        "phi_amp", "phi0", "alpha0", "theta_amp", "theta0", "frequency",
    )
    reversal_phases: ClassVar[tuple[float, ...]] = (0.25, 0.75)
    tabulate_phase: ClassVar[bool] = False  # angles come from an ODE solve
    state_size: ClassVar[int] = 2
    state_names: ClassVar[tuple[str, ...]] = ("alpha", "alpha_rate")

    def frequency(self, params):
        return params[5]

    def prescribed(self, phase, params):
        """``(φ, θ)`` (rad) at ``phase``."""
        x = 2.0 * jnp.pi * phase
        return jnp.stack([params[0] * jnp.sin(x) + params[1],
                          params[3] * jnp.cos(2.0 * x) + params[4]])

    def _prescribed_rates(self, t, params):
        f = self.frequency(params)

        def first(s):
            return jax.jvp(lambda x: self.prescribed(x, params), (s,), (jnp.ones_like(s),))

        (a, da), (_, dda) = jax.jvp(first, (f * t,), (jnp.ones_like(t),))
        return a, f * da, f * f * dda

    def _motion(self, t, z, params, ddalpha):
        (phi, theta), (dphi, dtheta), (ddphi, ddtheta) = self._prescribed_rates(t, params)
        a = jnp.stack([phi, theta, z[0]])
        da = jnp.stack([dphi, dtheta, z[1]])
        dda = jnp.stack([ddphi, ddtheta, ddalpha])
        return motion_from_angles(a, da, dda)

    def pitch_acceleration(self, t, z, params):
        """``α̈`` (rad/s²) of the tethered wing (module docstring)."""
        m0 = self._motion(t, z, params, jnp.zeros_like(z[0]))
        J = self.inertia_g
        inertial = J @ m0.domega_g + jnp.cross(m0.omega_g, J @ m0.omega_g)
        _, moment = factorised_forces(self.wing, self.aero, m0)
        spring = self.stiffness * (z[0] - params[2]) + self.damping * z[1]
        return (inertial[1] - moment[1] - spring) / J[1, 1]

    def state_field(self, t, z, params):
        """``ż = (α̇, α̈)`` at time ``t`` (s)."""
        return jnp.stack([z[1], self.pitch_acceleration(t, z, params)])

    def motion_from_state(self, t, z, params) -> WingMotion:
        return self._motion(t, z, params, self.pitch_acceleration(t, z, params))

    # --- the tethered periodic steady state -------------------------------------------------

    def _period_flow(self, z0, params, ts=None):
        period = 1.0 / self.frequency(params)
        saveat = diffrax.SaveAt(t1=True) if ts is None else diffrax.SaveAt(ts=ts)
        sol = diffrax.diffeqsolve(
            diffrax.ODETerm(lambda t, z, p: self.state_field(t, z, p)), diffrax.Tsit5(),
            0.0 * period, period, period / self.steps, z0, args=params,
            stepsize_controller=diffrax.ConstantStepSize(), max_steps=self.steps + 1,
            adjoint=diffrax.ForwardMode(), saveat=saveat,
        )
        return sol.ys

    def steady_state(self, params, z_guess=None, *, throw: bool = True):
        """``(z₀, residual)``: the periodic state at phase 0 (Newton shooting, implicit adjoint).

        ``throw=True`` raises (in the trace, :func:`check_steady_state`) when
        ``max |residual|`` exceeds ``tol`` or is not finite.
        """
        z0, residual, _ = self.steady_state_solution(params, z_guess)
        return (check_steady_state(z0, residual, self.tol) if throw else z0), residual

    def steady_state_solution(self, params, z_guess=None):
        """``(z₀, residual, result)``, ``result`` the optimistix outcome; never raises."""
        z_guess = jnp.stack([params[2], jnp.zeros_like(params[2])]) if z_guess is None else z_guess
        scale = jnp.stack([jnp.ones_like(params[5]), 2.0 * jnp.pi * params[5]])

        def fn(x, p):
            return (self._period_flow(x * scale, p)[-1] - x * scale) / scale

        sol = optx.root_find(fn, optx.Newton(rtol=1e-12, atol=1e-12), z_guess / scale,
                             args=params, max_steps=self.newton_steps, throw=False)
        z0 = sol.value * scale
        return z0, fn(sol.value, params) * scale, sol.result

    def states_at(self, phase, params, *, throw: bool = True):
        """Steady-state ``z`` (2, *phase.shape) at the given phases (``throw``: as :meth:`steady_state`)."""
        z0, _ = self.steady_state(params, throw=throw)
        phase = jnp.asarray(phase)
        flat = jnp.mod(phase.reshape(-1), 1.0)
        order = jnp.argsort(flat)
        ts = flat[order] / self.frequency(params)
        zs = self._period_flow(z0, params, ts)  # (n, 2)
        inv = jnp.argsort(order)
        return zs[inv].T.reshape((2, *phase.shape))

    def angles(self, phase, params):
        z = self.states_at(phase, params)
        phi, theta = self.prescribed(phase, params)
        return jnp.stack([phi, theta, z[0]])

    def angle_rates(self, phase, params):
        """Exact rates from the steady-state ODE solution (α̈ from the equation of motion)."""
        phase = jnp.asarray(phase)
        z = self.states_at(phase, params)
        t = phase / self.frequency(params)
        rates = jnp.vectorize(lambda tt, a, da: self._rates_one(tt, jnp.stack([a, da]), params),
                              signature="(),(),()->(3),(3),(3)")
        a, da, dda = rates(t, z[0], z[1])
        return jnp.moveaxis(a, -1, 0), jnp.moveaxis(da, -1, 0), jnp.moveaxis(dda, -1, 0)

    def _rates_one(self, t, z, params):
        (phi, theta), (dphi, dtheta), (ddphi, ddtheta) = self._prescribed_rates(t, params)
        dda = self.pitch_acceleration(t, z, params)
        return (jnp.stack([phi, theta, z[0]]), jnp.stack([dphi, dtheta, z[1]]),
                jnp.stack([ddphi, ddtheta, dda]))
