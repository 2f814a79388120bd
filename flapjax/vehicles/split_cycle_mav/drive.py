"""The split-cycle MAV's wing drive: DC motor, gear and four-bar on each wing, tethered.

Chosen numbers (not in §5.2; every value overridable through :func:`drive`):

* motor: ``K_T = C_m = 2.0 mN·m/A`` (V·s/rad), ``R_a = 3 Ω``, ``J_a = 1.0e-8 kg·m²``,
  ``J_g = 2.0e-9 kg·m²``, gear ``Γ = 10`` — a coreless micro motor of about 8 mm.
  At the hover frequency (≈ 295 rad/s at the crank, 2950 rad/s at the motor) the
  back-EMF alone is 5.9 V, the wing's air load (≈ 7.6 mN·m peak about the stroke
  axis) needs ≈ 1 V more across ``R_a`` and the wing's inertia another ≈ 2 V at
  the stroke reversals: 12 V covers the demand with margin, 7 V does not at the
  reversals and 5 V is below the back-EMF — the publication's ordering;
* linkage: ground 10 mm, rocker 5 mm, crank and coupler from
  :func:`flapjax.actuators.four_bar.design` for the wing's ±A stroke with no
  quick return (crank 3.92 mm, coupler 9.50 mm);
* inner loop: ``k_p = (2π · 150 Hz)²``, ``k_d = 2 · 0.7 · 2π · 150 Hz`` (well above the
  wingbeat, so the crank follows its split-cycle reference closely when the
  voltage allows).

The reference crank angle is the split cycle on the crank: ``θ_ref = 2π u(t)``
with ``u`` the kinematics' reference phase (constant speed ``ω − δ`` on one
half-turn, ``ω + σ`` on the other); the wing's stroke is then ``g(θ_l)``.
The wing's load on the crank: its inertia about the stroke axis (the thin plate's
``m S₂₁ / S``) and the simple model's air moment ``−k_D' φ̇|φ̇|``
(``k_D' = ½ρ C_D Σ c r³ Δr``).
"""

from __future__ import annotations

import diffrax
import jax
import jax.numpy as jnp
import numpy as np

from flapjax.actuators.four_bar import design
from flapjax.actuators.motor import (
    DCMotor,
    MotorLinkage,
    WingLoad,
    check_voltage,
    saturated,
)
from flapjax.vehicles.split_cycle_mav.preset import DEFAULTS, hover_omega, simple_coefficients

MOTOR = dict(armature_inertia=1.0e-8, gear_inertia=2.0e-9, torque_constant=2.0e-3,
             emf_constant=2.0e-3, resistance=3.0, gear_ratio=10.0)
LINKAGE = dict(l0=10e-3, l3=5e-3)
BANDWIDTH_HZ = 150.0


def drive(**motor) -> MotorLinkage:
    """Motor + linkage of one wing (SI), ``motor`` overriding keys of ``MOTOR``."""
    unknown = set(motor) - set(MOTOR)
    if unknown:
        raise ValueError(f"unknown motor parameter(s) {sorted(unknown)}; valid: {', '.join(MOTOR)}")
    w = 2 * np.pi * BANDWIDTH_HZ
    return MotorLinkage(motor=DCMotor(**{**MOTOR, **motor}),
                        linkage=design(DEFAULTS["amplitude"], **LINKAGE), kp=w * w, kd=1.4 * w)


def wing_load(vehicle) -> WingLoad:
    """The wing on its rocker: plate inertia about the stroke axis and the drag moment."""
    wing = vehicle.wing
    inertia = float(vehicle.wing_mass) * float(wing.moment(2, 1)) / float(wing.area)
    _, c_d = simple_coefficients(DEFAULTS["pitch_deg"])
    k = 0.5 * float(vehicle.aero.rho) * c_d * float(wing.moment(3, 1))
    return WingLoad(inertia=inertia, moment=lambda phi, rate: -k * rate * jnp.abs(rate))


def crank_reference(vehicle, u, side: int = 0, act: MotorLinkage | None = None):
    """``t ↦ (θ_ref, θ̇_ref, θ̈_ref)`` of wing ``side`` (0 left, 1 right) at controls ``u``.

    ``θ_ref = θ_front + s 2π u(t)``: at ``u = 0`` the wing is at its forward extreme (as the
    split-cycle stroke), and the crank turns the way (``s = ±1``) that starts it aft.
    """
    act = drive() if act is None else act
    params = vehicle.controls.wing_params(jnp.asarray(u, dtype=float))[side]
    kin = vehicle.kinematics
    f = kin.frequency(params)
    _, (front, _) = act.linkage.extremes()
    turn = -float(np.sign(act.linkage.ratio(jnp.asarray(front + 1e-3))[0]))

    def ref(t):
        u_ref, du = jax.jvp(lambda s: kin.reference_phase(s * f, params), (t,), (jnp.ones_like(t),))
        return front + turn * 2 * jnp.pi * u_ref, turn * 2 * jnp.pi * du, jnp.zeros_like(t)

    return ref


def run_tethered(vehicle, u=None, voltage_limit=12.0, n_cycles: int = 6, samples_per_cycle=200,
                 side: int = 0):
    """Integrate one wing's motor + linkage under the inner loop; the last cycle's measures.

    Returns a dict: ``stroke_error_rad`` (largest ``|φ − g(θ_ref)|`` over the last cycle),
    ``lift_ratio`` (the simple model's ``⟨φ̇²⟩`` over its reference value: the fraction
    of hover lift kept), ``saturated_fraction`` and ``peak_voltage_V``.
    """
    check_voltage(voltage_limit)
    if u is None:
        u = np.zeros(vehicle.controls.size)
    act, load = drive(), wing_load(vehicle)
    ref = crank_reference(vehicle, u, side, act)
    period = float(vehicle.period(jnp.asarray(u, dtype=float)))
    lim = None if voltage_limit is None else float(voltage_limit)
    term = diffrax.ODETerm(lambda t, z, _: act.field(t, z, ref, load, lim))
    z0 = jnp.stack([ref(jnp.asarray(0.0))[0], ref(jnp.asarray(0.0))[1]])
    ts = jnp.linspace((n_cycles - 1) * period, n_cycles * period, samples_per_cycle + 1)
    sol = diffrax.diffeqsolve(term, diffrax.Tsit5(), 0.0, n_cycles * period, period / 400, z0,
                              saveat=diffrax.SaveAt(ts=ts), max_steps=200_000,
                              stepsize_controller=diffrax.PIDController(rtol=1e-8, atol=1e-8))
    crank, rate = sol.ys[:, 0], sol.ys[:, 1]
    phi, phi_rate, _ = act.linkage.stroke_rates(crank, rate, jnp.zeros_like(rate))
    ref_crank, ref_rate, _ = jax.vmap(ref)(ts)
    phi_ref, phi_ref_rate, _ = act.linkage.stroke_rates(ref_crank, ref_rate, jnp.zeros_like(rate))
    volts = jax.vmap(lambda c, r, t: act.voltage(c, r, ref(t), load, lim))(crank, rate, ts)
    mean_sq = lambda x: float(jnp.mean(x[:-1] ** 2))
    return {
        "stroke_error_rad": float(jnp.max(jnp.abs(phi - phi_ref))),
        "lift_ratio": mean_sq(phi_rate) / mean_sq(phi_ref_rate),
        "saturated_fraction": float(np.mean(saturated(volts[:-1], lim))),
        "peak_voltage_V": float(jnp.max(jnp.abs(volts))),
    }


def voltage_study(vehicle, voltages=(5.0, 7.0, 12.0, None), **options) -> dict:
    """:func:`run_tethered` at each supply limit (``None``: unlimited), keyed by the limit."""
    return {v: run_tethered(vehicle, voltage_limit=v, **options) for v in voltages}


__all__ = ["LINKAGE", "MOTOR", "crank_reference", "drive", "hover_omega", "run_tethered",
           "voltage_study", "wing_load"]
