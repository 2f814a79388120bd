"""A DC motor and gear driving a wing's stroke through a four-bar linkage, SPEC §3.3.

The crank angle ``θ_l`` is the mechanical coordinate (it turns continuously;
the stroke ``φ = g(θ_l)`` swings out and back once per turn, :mod:`flapjax.actuators.four_bar`).
Motor (armature inertia ``J_a``, gear inertia ``J_g`` on the motor shaft,
torque constant ``K_T``, back-EMF constant ``C_m``, resistance ``R_a``,
inductance neglected: the electrical time constant is far below a wingbeat)
turning ``Γ`` times per crank turn, voltage ``u_m``::

    i = (u_m − C_m Γ θ̇_l) / R_a,       torque at the crank  Γ K_T i.

The wing hangs on the rocker with inertia ``I_w`` about the stroke axis and
an aerodynamic moment ``τ_aero`` about it; by virtual work the crank's equation is

    (Γ² (J_a + J_g) + I_w g'²) θ̈_l + I_w g' g'' θ̇_l² = Γ K_T i + g' τ_aero,

``g' = dφ/dθ_l``: the wing's air load and inertia act back on the motor.

Inner loop (feedback linearisation): for a reference crank angle ``θ_ref(t)``
the law asks ``θ̈_d = θ̈_ref + k_d (θ̇_ref − θ̇_l) + k_p (θ_ref − θ_l)``, inverts
the crank equation for the voltage that gives it, and the supply limits that
voltage to ``±voltage_limit`` (``None`` or ``inf``: unlimited).  Saturation is the physics of
a finite supply, reported by :func:`saturated`; a limit ≤ 0 is rejected.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from flapjax.actuators.four_bar import FourBar


def check_voltage(voltage_limit) -> None:
    """``ValueError`` for a supply voltage limit that is not positive (``None``: unlimited)."""
    if voltage_limit is None:
        return
    v = float(voltage_limit)
    if not (np.isfinite(v) and v > 0):
        raise ValueError(f"motor voltage limit must be positive (V), got {voltage_limit!r}")


class DCMotor(eqx.Module):
    """DC motor and gear: inertias (kg·m²), constants (N·m/A, V·s/rad), resistance (Ω), ratio."""

    armature_inertia: float
    gear_inertia: float
    torque_constant: float
    emf_constant: float
    resistance: float
    gear_ratio: float

    def __check_init__(self):
        for name in ("armature_inertia", "gear_inertia", "torque_constant", "emf_constant",
                     "resistance", "gear_ratio"):
            x = getattr(self, name)
            if isinstance(x, (int, float)) and not (np.isfinite(x) and x >= 0 and (
                    x > 0 or name == "gear_inertia")):
                raise ValueError(f"DC motor {name} must be positive, got {x!r}")

    @property
    def reflected_inertia(self):
        """``Γ² (J_a + J_g)``: the motor's inertia seen at the crank (kg·m²)."""
        return self.gear_ratio**2 * (self.armature_inertia + self.gear_inertia)

    def crank_torque(self, voltage, crank_rate):
        """Torque at the crank (N·m) for terminal ``voltage`` (V) at crank rate ``θ̇_l`` (rad/s)."""
        current = (voltage - self.emf_constant * self.gear_ratio * crank_rate) / self.resistance
        return self.gear_ratio * self.torque_constant * current

    def voltage_for(self, crank_torque, crank_rate):
        """Terminal voltage (V) giving ``crank_torque`` at ``crank_rate`` (the inverse of the above)."""
        current = crank_torque / (self.gear_ratio * self.torque_constant)
        return self.resistance * current + self.emf_constant * self.gear_ratio * crank_rate


class WingLoad(eqx.Module):
    """The wing on the rocker: inertia about the stroke axis (kg·m²) and its air moment.

    ``moment(φ, φ̇) = −drag · φ̇|φ̇|`` (N·m about the stroke axis, positive along φ),
    the quasi-steady drag moment with ``drag = ½ρ C_D Σ c r³ Δr`` (kg·m²).
    """

    inertia: float
    drag: float

    def moment(self, phi, rate):
        return -self.drag * rate * jnp.abs(rate) + 0.0 * phi


class MotorLinkage(eqx.Module):
    """Motor + gear + four-bar on one wing's stroke, with the feedback-linearising inner loop."""

    motor: DCMotor
    linkage: FourBar
    kp: float  # 1/s², inner-loop stiffness
    kd: float  # 1/s, inner-loop damping

    def dynamics_terms(self, crank, crank_rate, wing: WingLoad):
        """``(M, h)`` of ``M θ̈_l + h = Γ K_T i`` at the crank (air load and wing inertia included)."""
        g1, g2 = self.linkage.ratio(crank)
        phi = self.linkage.stroke(crank)
        tau = wing.moment(phi, g1 * crank_rate)
        mass = self.motor.reflected_inertia + wing.inertia * g1**2
        bias = wing.inertia * g1 * g2 * crank_rate**2 - g1 * tau
        return mass, bias

    def voltage(self, crank, crank_rate, reference, wing: WingLoad, voltage_limit=None):
        """Voltage (V) the inner loop applies; ``reference = (θ_ref, θ̇_ref, θ̈_ref)``."""
        ref, ref_rate, ref_acc = reference
        acc = ref_acc + self.kd * (ref_rate - crank_rate) + self.kp * (ref - crank)
        mass, bias = self.dynamics_terms(crank, crank_rate, wing)
        wanted = self.motor.voltage_for(mass * acc + bias, crank_rate)
        if voltage_limit is None:
            return wanted
        return jnp.clip(wanted, -voltage_limit, voltage_limit)

    def field(self, t, z, reference, wing: WingLoad, voltage_limit=None):
        """``ż`` of ``z = (θ_l, θ̇_l)`` under the inner loop; ``reference(t) -> (θ, θ̇, θ̈)``."""
        crank, rate = z[0], z[1]
        u = self.voltage(crank, rate, reference(t), wing, voltage_limit)
        mass, bias = self.dynamics_terms(crank, rate, wing)
        acc = (self.motor.crank_torque(u, rate) - bias) / mass
        return jnp.stack([rate, acc])


def saturated(voltages, voltage_limit, tol: float = 1e-9) -> np.ndarray:
    """Where the applied voltage sits at the supply limit (for a reported saturated fraction)."""
    if voltage_limit is None:
        return np.zeros(np.shape(voltages), bool)
    return np.abs(np.asarray(voltages)) >= voltage_limit * (1.0 - tol)
