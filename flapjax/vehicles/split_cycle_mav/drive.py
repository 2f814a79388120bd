"""The split-cycle MAV's wing drive: DC motor, gear and four-bar on each wing, tethered.

Chosen numbers (not in §5.2; every value overridable through :func:`drive`):

* motor: ``K_T = C_m = 2.0 mN·m/A`` (V·s/rad), ``R_a = 3 Ω``, ``J_a = 1.0e-8 kg·m²``,
  ``J_g = 2.0e-9 kg·m²``, gear ``Γ = 10`` — a coreless micro motor of about 8 mm.
  At the hover frequency (≈ 295 rad/s at the crank, 2950 rad/s at the motor) the
  back-EMF alone is 5.9 V, the wing's air load (≈ 7.6 mN·m peak about the stroke
  axis) needs ≈ 1 V more across ``R_a`` and the wing's inertia another ≈ 2 V at
  the stroke reversals: 12 V covers the demand with margin, 7 V does not at the
  reversals and 5 V is below the back-EMF — the publication's ordering (measured:
  the inner loop asks at most 10.1 V on the hover reference);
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

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax.actuators.four_bar import design, unwrap
from flapjax.actuators.motor import (
    DCMotor,
    MotorLinkage,
    WingLoad,
    check_voltage,
    saturated,
)
from flapjax.flight import fly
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


def wing_load(vehicle, wing_mass=None) -> WingLoad:
    """The wing on its rocker: plate inertia about the stroke axis and the drag moment.

    ``wing_mass`` (kg) replaces the vehicle's (the simple model's wings are massless
    on the body, but the motor still swings the real wing).
    """
    wing = vehicle.wing
    mass = float(vehicle.wing_mass) if wing_mass is None else float(wing_mass)
    inertia = mass * float(wing.moment(2, 1)) / float(wing.area)
    _, c_d = simple_coefficients(DEFAULTS["pitch_deg"])
    return WingLoad(inertia=inertia, drag=0.5 * float(vehicle.aero.rho) * c_d * float(wing.moment(3, 1)))


def _reference(t, kin, params, front, turn):
    """``(θ_ref, θ̇_ref, θ̈_ref)`` at ``t``: the split cycle on the crank (see :func:`crank_reference`)."""
    f = kin.frequency(params)
    u_ref, du = jax.jvp(lambda s: kin.reference_phase(s * f, params), (t,), (jnp.ones_like(t),))
    return front + turn * 2 * jnp.pi * u_ref, turn * 2 * jnp.pi * du, jnp.zeros_like(t)


def crank_frame(act: MotorLinkage) -> tuple[float, float]:
    """``(θ_front, s)``: the crank angle at the wing's forward extreme and the turning sense
    ``s = ±1`` that starts the wing aft (set-up time, NumPy)."""
    _, (front, _) = act.linkage.extremes()
    turn = -float(np.sign(act.linkage.ratio(jnp.asarray(front + 1e-3))[0]))
    return float(front), turn


HARMONICS = 24  # Fourier terms of the crank phase map


def crank_phase_map(act: MotorLinkage, amplitude: float, n: int = 1024) -> np.ndarray:
    """Fourier coefficients ``(a_k, b_k)``, ``k = 1 … HARMONICS``, of ``h(x) − x``.

    ``h`` is the crank phase (turns from ``θ_front`` in the sense ``s``) at which the
    linkage gives the stroke ``A cos 2πx``: by the inverse kinematics on the branch
    of the stroke's direction, unwrapped (NumPy, set-up time).  With
    ``θ_ref = θ_front + s 2π h(u)`` the wing follows the split cycle exactly.
    """
    front, turn = crank_frame(act)
    x = np.arange(n) / n
    rate = -np.sin(2 * np.pi * x)
    rate[0], rate[n // 2] = -1.0, 1.0
    crank = np.asarray(act.linkage.crank_angle(jnp.asarray(amplitude * np.cos(2 * np.pi * x)),
                                               jnp.asarray(np.sign(rate))))
    turns = turn * (unwrap(np.append(crank, crank[0])) - front) / (2 * np.pi)
    turns = turns - np.round(turns[0])
    resid = turns[:-1] - x
    c = np.fft.rfft(resid) / n
    k = np.arange(1, HARMONICS + 1)
    return np.stack([2 * c.real[k], -2 * c.imag[k]]), float(c.real[0])


def crank_phase(x, coefficients, mean):
    """``h(x)`` of :func:`crank_phase_map` (traced)."""
    a, b = coefficients
    k = jnp.arange(1, a.shape[0] + 1)
    arg = 2 * jnp.pi * k * x[..., None]
    return x + mean + jnp.sum(a * jnp.cos(arg) + b * jnp.sin(arg), axis=-1)


def _reference_args(vehicle, u, side, act):
    params = vehicle.controls.wing_params(jnp.asarray(u, dtype=float))[side]
    front, turn = crank_frame(act)
    return vehicle.kinematics, params, jnp.asarray(front), jnp.asarray(turn)


def crank_reference(vehicle, u, side: int = 0, act: MotorLinkage | None = None):
    """``t ↦ (θ_ref, θ̇_ref, θ̈_ref)`` of wing ``side`` (0 left, 1 right) at controls ``u``.

    ``θ_ref = θ_front + s 2π u(t)``: at ``u = 0`` the wing is at its forward extreme (as the
    split-cycle stroke), and the crank turns the way (``s = ±1``) that starts it aft.
    """
    args = _reference_args(vehicle, u, side, drive() if act is None else act)
    return lambda t: _reference(t, *args)


class TetheredDrive(eqx.Module):
    """One wing's motor + linkage under its inner loop on the tethered reference, as a
    model ``(t, z, u) -> ż`` for :func:`flapjax.fly` (``z = (θ, θ̇)``; no controls)."""

    act: MotorLinkage
    load: WingLoad
    limit: jnp.ndarray
    ref_args: tuple

    def __call__(self, t, z, u):
        return self.act.field(t, z, lambda s: _reference(s, *self.ref_args), self.load, self.limit)


@eqx.filter_jit
def _measures(args, ys, ts):
    act, load, lim, ref_args = args
    crank, rate = ys[:, 0], ys[:, 1]
    zero = jnp.zeros_like(rate)
    _, phi_rate, _ = act.linkage.stroke_rates(crank, rate, zero)
    phi = act.linkage.stroke(crank)
    ref_crank, ref_rate, _ = jax.vmap(lambda s: _reference(s, *ref_args))(ts)
    phi_ref, phi_ref_rate, _ = act.linkage.stroke_rates(ref_crank, ref_rate, zero)
    volts = jax.vmap(lambda c, r, s: act.voltage(c, r, _reference(s, *ref_args), load, lim))(
        crank, rate, ts)
    return phi - phi_ref, phi_rate, phi_ref_rate, volts


def run_tethered(vehicle, u=None, voltage_limit=12.0, n_cycles: int = 6, samples_per_cycle=200,
                 side: int = 0):
    """Integrate one wing's motor + linkage under the inner loop; the last cycle's measures.

    Returns a dict: ``stroke_error_rad`` (largest ``|φ − g(θ_ref)|`` over the last cycle),
    ``lift_ratio`` (the simple model's ``⟨φ̇²⟩`` over its reference value: the fraction
    of hover lift kept), ``saturated_fraction`` and ``peak_voltage_V``.
    """
    check_voltage(voltage_limit)
    u = np.zeros(vehicle.controls.size) if u is None else vehicle.check_controls(u)
    act = drive()
    ref_args = _reference_args(vehicle, u, side, act)
    lim = jnp.asarray(np.inf if voltage_limit is None else float(voltage_limit))
    args = (act, wing_load(vehicle), lim, ref_args)
    period = float(vehicle.period(jnp.asarray(u, dtype=float)))
    ref0 = _reference(jnp.asarray(0.0), *ref_args)
    run = fly(TetheredDrive(*args), None, jnp.stack([ref0[0], ref0[1]]), n_cycles * period,
              u=jnp.zeros(0), control_dt=period, saves=samples_per_cycle, rtol=1e-8, atol=1e-8,
              max_steps=16_384)
    ts, ys = run.t[-samples_per_cycle - 1:], run.y[-samples_per_cycle - 1:]
    err, phi_rate, phi_ref_rate, volts = _measures(args, ys, ts)
    mean_sq = lambda x: float(jnp.mean(x[:-1] ** 2))
    limit = None if voltage_limit is None else float(voltage_limit)
    return {
        "stroke_error_rad": float(jnp.max(jnp.abs(err))),
        "lift_ratio": mean_sq(phi_rate) / mean_sq(phi_ref_rate),
        "saturated_fraction": float(np.mean(saturated(np.asarray(volts)[:-1], limit))),
        "peak_voltage_V": float(jnp.max(jnp.abs(volts))),
    }


def voltage_study(vehicle, voltages=(5.0, 7.0, 12.0, None), **options) -> dict:
    """:func:`run_tethered` at each supply limit (``None``: unlimited), keyed by the limit."""
    return {v: run_tethered(vehicle, voltage_limit=v, **options) for v in voltages}


__all__ = ["LINKAGE", "MOTOR", "crank_frame", "crank_phase", "crank_phase_map", "crank_reference",
           "drive", "hover_omega", "run_tethered",
           "voltage_study", "wing_load"]
