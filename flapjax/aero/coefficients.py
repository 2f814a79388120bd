"""Quasi-steady force-coefficient models: signed angle of attack α → (C_L, C_D).

The angle of attack handed to every model is *signed*,
``α = atan2(-U_n, U_c)`` in ``(-π, π]``, with ``(U_c, U_n)`` the strip's velocity
along the chord (towards the leading edge) and along the wing normal ``z_g``
(see :mod:`flapjax.aero.blade_element`).  Lift is ``C_L`` times the unit vector
``U`` turned by +90° in the chordwise plane, drag ``C_D`` opposite ``U``.

Fits published for ``0 ≤ α ≤ 90°`` on a symmetric (flat) wing are extended to
the whole circle by the flat plate's symmetries: with the acute angle
``a = min(|α|, π − |α|)`` between flow and chord line,
``C_L(α) = sign(sin 2α) f_L(a)`` and ``C_D(α) = f_D(a)``, with a small analytic
closure of ``f_L`` at 0° and 90° that keeps lift continuous
(:class:`AbstractSymmetricFit`).
A cambered model (bat) uses the signed angle directly.

Models: :class:`Dickinson1999`, :class:`UsherwoodHawkmoth`,
:class:`SamaraFlatPlate`, :class:`CamberedThinPlate`; also :class:`ThinPlate`
(``A sin 2α``, ``B − C cos 2α``), the RoboBee fit, and :class:`ConstantCoefficients`
(the split-cycle MAV's ``L = k_L φ̇²`` model).
"""

from __future__ import annotations

import abc

import equinox as eqx
import jax
import jax.numpy as jnp

_DEG = jnp.pi / 180.0


class AbstractCoefficients(eqx.Module):
    @abc.abstractmethod
    def __call__(self, alpha):
        """``(C_L, C_D)`` at signed angle of attack ``alpha`` (rad)."""

    def cambered(self, alpha, alpha0):
        """``(C_L, C_D)`` of a wing whose zero-lift angle is moved by ``alpha0`` (rad).

        Only models written in ``α − α₀`` define it (:class:`CamberedThinPlate`);
        a time-varying camber (``WingMotion.alpha0``) on any other model is refused.
        """
        raise TypeError(f"{type(self).__name__} has no zero-lift angle: a motion with a "
                        f"zero-lift angle alpha0 needs the cambered_thin_plate model")


class AbstractSymmetricFit(AbstractCoefficients):
    """A fit on ``0 ≤ a ≤ π/2`` extended by flat-plate symmetry.

    The extension makes ``C_L`` odd about 0° and about 90°, so a fit whose lift
    does not vanish there (Usherwood: 0.225 at 90°; Dickinson: 0.10; the samara
    plate: 0.13 at 0° and 90°) would jump as the flow crosses those angles — in
    hover that happens near every stroke reversal, and a jump in the integrand
    makes the cycle average non-differentiable in the controls.  The *closure*
    subtracts ``f_L(0)(1 − x)^p + f_L(π/2) x^p`` with ``x = 2a/π`` (analytic, so
    smooth kinematics still give spectral convergence): lift then vanishes at 0°
    and 90° and is continuous on the whole circle, while the fit moves by less
    than ``|f_L(end)| (2/3)^p`` for ``a`` within 30° of the other end (2e-3 for
    the Usherwood fit at 60° with the default ``p = 12``).  ``closure_power=0``
    turns it off; :meth:`fit` is always the published formula.
    """

    closure_power: int = eqx.field(static=True, default=12, kw_only=True)

    @abc.abstractmethod
    def fit(self, a):
        """``(f_L, f_D)`` at the acute angle ``a`` (rad): the published formula."""

    def lift_drag(self, a):
        """``(f_L, f_D)`` with the lift closure applied, at the acute angle ``a``."""
        f_l, f_d = self.fit(a)
        p = self.closure_power
        if p:
            with jax.ensure_compile_time_eval():
                l0 = self.fit(jnp.asarray(0.0))[0]
                l90 = self.fit(jnp.asarray(jnp.pi / 2))[0]
            x = a / (jnp.pi / 2)
            f_l = f_l - l0 * (1.0 - x) ** p - l90 * x**p
        return f_l, f_d

    def __call__(self, alpha):
        mag = jnp.abs(alpha)
        obtuse = mag > jnp.pi / 2
        f_l, f_d = self.lift_drag(jnp.where(obtuse, jnp.pi - mag, mag))
        return jnp.sign(alpha) * jnp.where(obtuse, -f_l, f_l), f_d


class Dickinson1999(AbstractSymmetricFit):
    """Robofly fit (Dickinson et al. 1999); α in degrees inside the sines:
    ``C_L = 0.225 + 1.58 sin(2.13 α − 7.20°)``, ``C_D = 1.92 − 1.55 cos(2.04 α − 9.82°)``.
    The eight numbers are fields (the published values by default), so a refit to
    measured coefficients (:func:`flapjax.study.coefficients.fit_coefficients`) moves them."""

    lift_mean: float = 0.225
    lift_amplitude: float = 1.58
    lift_rate: float = 2.13
    lift_offset_deg: float = 7.20
    drag_mean: float = 1.92
    drag_amplitude: float = 1.55
    drag_rate: float = 2.04
    drag_offset_deg: float = 9.82

    def fit(self, a):
        d = a / _DEG
        c_l = self.lift_mean + self.lift_amplitude * jnp.sin(
            (self.lift_rate * d - self.lift_offset_deg) * _DEG)
        c_d = self.drag_mean - self.drag_amplitude * jnp.cos(
            (self.drag_rate * d - self.drag_offset_deg) * _DEG)
        return c_l, c_d


class UsherwoodHawkmoth(AbstractSymmetricFit):
    """Kim & Han's fit to Usherwood's revolving hawkmoth wing; α in degrees."""

    def fit(self, a):
        d = a / _DEG
        c_l = 15.84 * jnp.sin(0.04167 * d + 0.0262) + 14.74 * jnp.sin(0.04238 * d - 3.109) + 0.0654
        c_d = 22.55 * jnp.sin(0.02481 * d + 0.595) + 21.87 * jnp.sin(0.02607 * d + 3.761) + 0.0983
        return c_l, c_d


class SamaraFlatPlate(AbstractSymmetricFit):
    """Bai et al.'s flat samara wings: ``0.130 + 1.672 sin 2α``, ``0.046 + 1.142(1 − cos 2α)``."""

    def fit(self, a):
        return 0.130 + 1.672 * jnp.sin(2 * a), 0.046 + 1.142 * (1.0 - jnp.cos(2 * a))


class ThinPlate(AbstractCoefficients):
    """``C_L = A sin 2α``, ``C_D = B − C cos 2α`` (RoboBee: 1.8, 1.9, 1.5)."""

    lift: float = 1.8
    drag0: float = 1.9
    drag2: float = 1.5

    def __call__(self, alpha):
        return self.lift * jnp.sin(2 * alpha), self.drag0 - self.drag2 * jnp.cos(2 * alpha)


class ConstantCoefficients(AbstractCoefficients):
    """Lift and drag coefficients independent of the angle: ``C_L = lift · sign(sin 2α)``, ``C_D = drag``.

    The sign makes lift flip with the flow across the chord, as the flat-plate
    extension does, so a wing that feathers through 90° at reversal lifts in both
    half-strokes.  On a wing at rest relative to the body each strip then gives
    ``½ρ C_L c r² φ̇² Δr``: the quasi-steady model ``L = k_L φ̇²``, ``D = k_D φ̇²``
    with ``k = ½ρ C I_A``, ``I_A = Σ c r² Δr`` (Doman et al.).  The sign jumps
    where the flow is along or across the chord; the force is continuous only where
    that happens at zero airspeed (the stroke reversals of a wing flipping there).
    """

    lift: float = 1.0
    drag: float = 1.0

    def __call__(self, alpha):
        return self.lift * jnp.sign(jnp.sin(2.0 * alpha)), self.drag + 0.0 * alpha


class CamberedThinPlate(AbstractCoefficients):
    """``C_L = A sin 2(α − α₀)``, ``C_D = B − C cos 2(α − α₀)``; α₀ the zero-lift angle (rad).

    The defaults for A, B, C are the thin-plate values above; α₀ < 0 for a wing
    cambered towards ``-z_g`` (lift at zero geometric angle).
    """

    lift: float = 1.8
    drag0: float = 1.9
    drag2: float = 1.5
    alpha0: float = 0.0

    def __call__(self, alpha):
        return self.cambered(alpha, 0.0)

    def cambered(self, alpha, alpha0):
        """The coefficients with the zero-lift angle ``self.alpha0 + alpha0``."""
        x = 2.0 * (alpha - self.alpha0 - alpha0)
        return self.lift * jnp.sin(x), self.drag0 - self.drag2 * jnp.cos(x)


MODELS = {
    "dickinson1999": Dickinson1999,
    "usherwood_hawkmoth": UsherwoodHawkmoth,
    "samara_flat_plate": SamaraFlatPlate,
    "cambered_thin_plate": CamberedThinPlate,
    "thin_plate": ThinPlate,
    "constant": ConstantCoefficients,
}


def coefficient_model(name: str, **kwargs) -> AbstractCoefficients:
    """A coefficient model by name (see ``MODELS``)."""
    try:
        return MODELS[name](**kwargs)
    except KeyError:
        raise ValueError(
            f"unknown coefficient model {name!r}; valid: {', '.join(MODELS)}"
        ) from None
