"""The samara on the generic free-flight dynamics: a blade fixed to a spinning body.

In the spinning craft frame C (:mod:`flapjax.vehicles.samara.dynamics`: z the spin
axis, blade 1 along +y and moving along +x) the blades do not move relative to
the body.  The vehicle is then a body that spins, one ``"rotor"``-paired
surface held at the blade pitch (:class:`~flapjax.kinematics.held.HeldAngles`,
``φ = θ = 0``, ``α = pitch − π/2``) and the tip propellers as thrusters
(:class:`~flapjax.vehicles.samara.preset.TipPropellers`, which ride on the
blade: they read its stroke angle, here zero).  Its free flight is
:class:`flapjax.dynamics.FlightDynamics`: blade elements at every instant with
the body's velocity and rate, the momentum inflow, the distributed wings — no
lumped coefficient.  The publication's full model
(:mod:`~flapjax.vehicles.samara.dynamics`: ``C_T``, ``C_Q`` and the derivatives
``b, c, κ`` fitted to the same blade elements) is its cycle-averaged summary;
:func:`full_state` maps a state of this vehicle to that model's layout, and
:func:`thrust_controls` the propeller thrusts to this vehicle's controls, so the
publication's controller can fly either.

Controls ``(thrust, d_thrust)`` (N): the spin rate is a state here.  The
held surface's "frequency" is the revolution frequency at the preset's
``spin_rate``; it only sets the default control period.

Mass model: the body counts each blade as a point mass at the hub (the
generic convention of :mod:`flapjax.dynamics.wings`); with ``wing_inertia``
the blades are the planform's strips, mass ∝ chord, centred at mid-chord of
each strip (the lumped model's plates sit on the span axis, so their inertias
differ by the chordwise offsets, 1 % of ``I_z``).

Hover is an equilibrium of the body-frame equations: upright, ``v = 0``,
``ω = (0, 0, Ω*)``.  :func:`spinning_hover` solves ``v̇_z = 0, ω̇_z = 0`` for
``(Ω*, thrust)`` by Newton (optimistix) on the vector field itself; it equals
the non-spinning preset's hover trim, where the revolution average of the
steadily revolving blade is the same constant wrench.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from flapjax import status as st
from flapjax.aero.coefficients import SamaraFlatPlate
from flapjax.aero.unsteady import with_unsteady
from flapjax.analysis import periodic_map
from flapjax.controls import ControlSpace
from flapjax.dynamics import rigid_body as rb
from flapjax.dynamics.vehicle import FlightDynamics
from flapjax.kinematics.held import HeldAngles
from flapjax.status import ConvergenceError, Status
from flapjax.vehicle import Vehicle, as_array
from flapjax.vehicles.samara import preset

NAME = "samara_spinning"
#: lift closure power of the free-flight blade: continuous lift through 0°, 1 % off the fit at 9°
LIFT_CLOSURE = 24


def _controls(p) -> ControlSpace:
    """``(thrust, d_thrust)`` → per-wing ``(φ, θ, α, frequency)`` (held)."""
    b = np.array([0.0, 0.0, p["blade_pitch_deg"] * preset.DEG - 0.5 * np.pi,
                  p["spin_rate"] / (2.0 * np.pi)])
    thrust = 0.5 * preset.PUBLISHED["C_Q"] * p["spin_rate"] ** 2 / (2 * p["r_m"])
    return ControlSpace(
        names=("thrust", "d_thrust"), units=("N", "N"),
        nominal=jnp.asarray([thrust, 0.0]),
        ranges=jnp.asarray([[0.0, 0.1], [-0.05, 0.05]]),
        limits=jnp.asarray([[-1.0, 1.0], [-2.0, 2.0]]),
        A_left=jnp.zeros((4, 2)), b_left=jnp.asarray(b),
        A_right=jnp.zeros((4, 2)), b_right=jnp.asarray(b),
    )


def spinning_vehicle(n_strips: int = 20, *, closure_power: int = LIFT_CLOSURE, unsteady=False,
                     **overrides) -> Vehicle:
    """The samara in its spinning frame, a :class:`~flapjax.Vehicle` for ``flapjax.simulate``.

    ``overrides``: any key of :data:`~flapjax.vehicles.samara.preset.DEFAULTS`.
    ``closure_power``: the lift closure of the flat-plate fit
    (:class:`~flapjax.aero.coefficients.AbstractSymmetricFit`; 0 = the published
    fit, whose lift jumps by 0.26 where a strip's flow crosses 0°).
    ``unsteady``: ``True`` (or a :class:`~flapjax.aero.unsteady.Wagner`) gives the blade the
    unsteady strip model (:mod:`flapjax.aero.unsteady`: Wagner lag of the ¾-chord downwash,
    apparent mass and Theodorsen's pitch-rate moment); its states follow the rigid ones.
    """
    if unsteady is not False:
        return with_unsteady(spinning_vehicle(n_strips, closure_power=closure_power, **overrides),
                             unsteady)
    rotating = preset.vehicle(n_strips, **overrides)
    p = {**preset.DEFAULTS, **overrides}
    mass, _, inertia = preset.component_model(p, wings="hub")
    blade = eqx.tree_at(lambda s: s.kinematics, rotating.surface, HeldAngles())
    blade = eqx.tree_at(lambda s: s.aero.coefficients, blade,
                        SamaraFlatPlate(closure_power=int(closure_power)))
    return Vehicle(
        name=NAME, mass=as_array(mass), inertia_b=as_array(inertia),
        attitude_wb=as_array(np.eye(3)), surfaces=(blade,), controls=_controls(p),
        thrusters=rotating.thrusters,
        info=rotating.info.replace(trim_inputs=(), trim_equations=(), sections=("simulate",),
                                   title=rotating.info.title + " Spinning frame."),
    ).check()


def hover_state(omega_z, position_w=(0.0, 0.0, 0.0)):
    """Rigid state (13,): upright at ``position_w`` (m), at rest, spinning at ``omega_z`` (rad/s)."""
    return rb.rigid_state(position_w=position_w, omega_b=jnp.stack([0.0, 0.0, omega_z]))


def _hover_residual(_, x, args):
    """``(v̇_z, ω̇_z R)`` at the upright spinning state of scaled unknowns ``x``."""
    dyn, scale = args
    omega_z, thrust = x[0] * scale[0], x[1] * scale[1]
    u = jnp.stack([thrust, 0.0])
    f = dyn(0.0, dyn.with_steady_aero(0.0, hover_state(omega_z), u), u)
    return jnp.stack([f[rb.VELOCITY][2], f[rb.OMEGA][2] * scale[2]])


@eqx.filter_jit
def _hover_solve(dyn, x0, scale, rtol, atol, max_steps):
    # an equilibrium is a fixed point of the flow over any period: solved on its residual
    return periodic_map.fixed_point(None, x0, (dyn, scale), residual=_hover_residual, rtol=rtol,
                                    atol=atol, max_steps=max_steps, throw=False,
                                    what="spinning hover")


class SpinningHover(eqx.Module):
    """``omega_z`` (rad/s, signed, spin about −z), ``thrust`` (N, each propeller), ``status``."""

    omega_z: float
    thrust: float
    status: Status
    residual: float

    @property
    def converged(self) -> bool:
        return bool(st.ok(self.status))


def spinning_hover(vehicle: Vehicle | None = None, *, rtol=1e-12, atol=1e-12, max_steps=32,
                   throw: bool = True) -> SpinningHover:
    """Hover of the spinning vehicle: ``(Ω*, thrust)`` with ``v̇_z = ω̇_z = 0`` (Newton)."""
    v = spinning_vehicle() if vehicle is None else vehicle
    dyn = FlightDynamics(v)
    p0 = float(v.controls.b_left[3]) * 2.0 * np.pi
    t0 = float(v.controls.nominal[0])
    scale = jnp.asarray([p0, t0, float(v.surface.planform.r[-1])])  # rad/s, N, m
    sol = _hover_solve(dyn, jnp.asarray([-1.0, 1.0]), scale, rtol, atol, max_steps)
    x = np.asarray(sol.value) * np.asarray(scale[:2])
    u = jnp.asarray([x[1], 0.0])
    f = dyn(0.0, dyn.with_steady_aero(0.0, hover_state(x[0]), u), u)
    res = float(max(abs(f[rb.VELOCITY][2]), abs(f[rb.OMEGA][2]) * float(scale[2])))
    status = sol.status
    if throw and not st.ok(status):
        raise ConvergenceError(
            f"spinning_hover: Newton did not converge ({st.describe(status)}); "
            f"residual {res:.3g} m/s²", status)
    return SpinningHover(float(x[0]), float(x[1]), status, res)


def thrust_controls(thrusts):
    """Propeller thrusts ``(t_p,1, t_p,2)`` (N) → controls ``(thrust, d_thrust)``."""
    return jnp.stack([0.5 * (thrusts[0] + thrusts[1]), thrusts[0] - thrusts[1]])


def full_state(y):
    """Generic state ``(p_w, q_wb, v_b, ω_b)`` → the full model's ``(P_w, Ṗ_w, q_wc, Ω_c)``."""
    q = y[rb.QUAT]
    return jnp.concatenate([y[rb.POSITION], rb.rotation(q) @ y[rb.VELOCITY],
                            q / jnp.sqrt(q @ q), y[rb.OMEGA]])


__all__ = ["LIFT_CLOSURE", "NAME", "SpinningHover", "full_state", "hover_state",
           "spinning_hover", "spinning_vehicle", "thrust_controls"]
