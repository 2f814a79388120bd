"""Prescribed articulated wing segments: each segment's pose relative to the body as Fourier series.

A wing is cut into ``N`` segments: one :class:`~flapjax.vehicle.Surface`
whose planform has one strip per segment (its span origin ``r = 0`` at the
segment's quarter chord) and whose kinematics is a :class:`SegmentKinematics`,
which gives every strip its own frame and moving reference point (one surface,
so the segments are evaluated together, vectorised).  A segment's nine *channels*
(:data:`CHANNELS`) are periodic functions of the wingbeat phase ``s = f t``:

``x_m, y_m, z_m``
    its quarter-chord point (the reference point of its strips) relative to
    the surface's hinge, in the surface's stroke-plane frame S (a bat preset
    puts the hinge at the body origin and ``S = B``), m;
``yaw_rad, roll_rad, pitch_rad``
    its orientation, ``R_sg = Rz(yaw) · Rx(roll) · Ry(−pitch)``: with all three
    zero the span ``y_g`` points left (``+y_s``), the chord ``x_g`` forward and
    the normal ``z_g`` up; ``roll > 0`` lifts the (left) tip, ``pitch > 0``
    raises the leading edge (the geometric angle of attack in forward flight),
    ``yaw > 0`` sweeps the tip back;
``chord_m, width_m``
    chord and spanwise width (the planform's one strip is scaled by
    ``chord / reference_chord`` and ``width / reference_width``);
``alpha0_rad``
    the zero-lift angle from camber (``< 0`` for a membrane cambered to lift),
    read by :class:`~flapjax.aero.coefficients.CamberedThinPlate`.

Each channel is ``a₀ + Σ_k a_k cos 2πks + b_k sin 2πks``; the coefficients are the
array leaf ``coefficients`` of shape ``(N, 9, 2H + 1)`` (columns ``a₀, a₁, b₁, …``),
so they can be differentiated, vmapped over (Monte Carlo) or refitted
(:func:`fit_series`, linear least squares).  The left wing is given; the
surface's ``"mirror"`` pairing makes the right one.

The per-side parameters (:data:`PARAM_NAMES`, the controls a vehicle maps onto
them) modulate the series exactly, for any coefficients:

* ``frequency_hz``: the wingbeat frequency;
* ``amplitude_scale``: the oscillating part of the position and angle
  channels about their cycle means is multiplied by it (1 = as given);
* ``twist_rad``: ``pitch += twist · span_fraction`` (a linear washout, tip most);
* ``camber_scale``: ``α₀`` is multiplied by it (0 = flat membrane).

Rates are exact: nested ``jax.jvp`` in the phase for the channels, the angular
velocity ``Ω_g`` (``R_sgᵀ Ṙ_sg = skew(Ω_g)``) in closed form from the Euler rates,
its rate by one ``jax.jvp``.
"""

from __future__ import annotations

from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np

from flapjax.kinematics.base import AbstractKinematics, WingMotion, phase_rates

CHANNELS = ("x_m", "y_m", "z_m", "yaw_rad", "roll_rad", "pitch_rad", "chord_m", "width_m",
            "alpha0_rad")
PARAM_NAMES = ("frequency_hz", "amplitude_scale", "twist_rad", "camber_scale")
NOMINAL = (9.57, 1.0, 0.0, 1.0)  # as given: no modulation (the frequency the bat preset's)
_POSE = slice(0, 6)
_PITCH, _CHORD, _WIDTH, _ALPHA0 = 5, 6, 7, 8


def n_harmonics(coefficients) -> int:
    """``H`` of a coefficient array with ``2H + 1`` columns."""
    return (np.shape(coefficients)[-1] - 1) // 2


def fourier_basis(phase, harmonics: int):
    """``(2H + 1, *phase.shape)``: ``1, cos 2πs, sin 2πs, …, cos 2πHs, sin 2πHs``."""
    xp = jnp if isinstance(phase, jax.Array) else np
    rows = [xp.ones_like(phase)]
    for k in range(1, harmonics + 1):
        rows += [xp.cos(2 * np.pi * k * phase), xp.sin(2 * np.pi * k * phase)]
    return xp.stack(rows)


def evaluate_series(coefficients, phase):
    """Channel values ``(…, *phase.shape)`` of coefficients ``(…, 2H + 1)`` at ``phase``."""
    basis = fourier_basis(phase, n_harmonics(coefficients))
    return jnp.tensordot(coefficients, basis, axes=1)


def fit_series(phase, values, harmonics: int):
    """Least-squares Fourier coefficients of samples, and the fit's RMS residual per channel.

    ``phase`` ``(n,)`` in cycles, ``values`` ``(…, n)``.  Returns
    ``(coefficients (…, 2H + 1), rms_residual (…,))`` (NumPy).  Needs
    ``n ≥ 2H + 1`` distinct phases.
    """
    phase = np.asarray(phase, dtype=float)
    values = np.asarray(values, dtype=float)
    basis = fourier_basis(phase, harmonics).T  # (n, 2H+1)
    if len(np.unique(np.mod(phase, 1.0))) < basis.shape[1]:
        raise ValueError(f"a fit with {harmonics} harmonics needs at least {basis.shape[1]} "
                         f"distinct phases in the cycle, got {len(np.unique(np.mod(phase, 1.0)))}")
    flat = values.reshape(-1, phase.size).T
    coef, *_ = np.linalg.lstsq(basis, flat, rcond=None)
    resid = flat - basis @ coef
    rms = np.sqrt(np.mean(resid**2, axis=0))
    return coef.T.reshape(values.shape[:-1] + (basis.shape[1],)), rms.reshape(values.shape[:-1])


def fit_series_jax(phase, values, harmonics: int):
    """:func:`fit_series` traced (a fixed phase grid; the samples may be traced, e.g. noisy)."""
    basis = jnp.asarray(fourier_basis(np.asarray(phase, dtype=float), harmonics).T)
    pinv = jnp.linalg.pinv(basis)  # (2H+1, n)
    return jnp.einsum("kn,...n->...k", pinv, values)


def segment_rotation(yaw, roll, pitch):
    """``R_sg = Rz(yaw) Rx(roll) Ry(−pitch)`` in closed form (trailing sample axes allowed)."""
    return segment_rotation_trig(jnp.cos(jnp.stack([yaw, roll, pitch])),
                                 jnp.sin(jnp.stack([yaw, roll, pitch])))


def segment_rotation_trig(cos_a, sin_a):
    """:func:`segment_rotation` from ``cos`` and ``sin`` of ``(yaw, roll, pitch)``."""
    c_y, s_y, c_r, s_r = cos_a[0], sin_a[0], cos_a[1], sin_a[1]
    c_p, s_p = cos_a[2], -sin_a[2]  # of −pitch
    a = ((c_y, -s_y * c_r, s_y * s_r), (s_y, c_y * c_r, -c_y * s_r), (0.0 * c_y, s_r, c_r))
    rows = [(c_p * r[0] - s_p * r[2], r[1], s_p * r[0] + c_p * r[2]) for r in a]
    return jnp.stack([jnp.stack(list(r)) for r in rows])


def segment_omega_trig(cos_a, sin_a, rates):
    """Angular velocity of ``R_sg`` in its own frame G from the angles' trig and rates.

    ``Ω = Ry(c)ᵀ Rx(roll)ᵀ ẏaw e_z + Ry(c)ᵀ roll̇ e_x + ċ e_y`` with ``c = −pitch``.
    """
    c_r, s_r = cos_a[1], sin_a[1]
    c_p, s_p = cos_a[2], -sin_a[2]
    d_yaw, d_roll, d_c = rates[0], rates[1], -rates[2]
    return jnp.stack([d_roll * c_p - d_yaw * s_p * c_r, d_yaw * s_r + d_c,
                      d_roll * s_p + d_yaw * c_p * c_r])


class SegmentKinematics(AbstractKinematics):
    """A wing of ``N`` articulated segments, each pose channel a Fourier series (module docstring).

    Every leaf of the :class:`~flapjax.kinematics.base.WingMotion` it gives has a
    segment axis after its component axes (``R_sg`` ``(3, 3, N, …)``,
    ``omega_g`` ``(3, N, …)``, ``alpha0`` ``(N, …)``): one frame per strip of
    the surface's ``N``-strip planform (:func:`flapjax.aero.blade_element.segment_loads`).
    """

    articulated: ClassVar[bool] = True

    coefficients: jnp.ndarray  # (N, 9, 2H + 1), channels CHANNELS
    span_fraction: jnp.ndarray  # (N,) where twist acts: 0 at the root, 1 at the tip
    reference_chord: jnp.ndarray  # (N,) m: the planform's chords (chord_scale = c(t)/this)
    reference_width: jnp.ndarray  # (N,) m: the planform's strip widths
    param_names: ClassVar[tuple[str, ...]] = PARAM_NAMES

    @property
    def n_segments(self) -> int:
        return int(self.coefficients.shape[0])

    def frequency(self, params):
        return params[0]

    def channels(self, phase, params):
        """The nine modulated channels ``(9, N, *phase.shape)`` at ``phase`` (cycles)."""
        raw = jnp.moveaxis(evaluate_series(self.coefficients, phase), 1, 0)
        extra = (1,) * jnp.ndim(phase)
        mean = jnp.moveaxis(self.coefficients[:, :, 0], 1, 0).reshape(raw.shape[:2] + extra)
        span = self.span_fraction.reshape((-1,) + extra)
        pose = mean[_POSE] + params[1] * (raw[_POSE] - mean[_POSE])
        pitch = pose[_PITCH] + params[2] * span
        return jnp.concatenate([pose[:_PITCH], pitch[None], raw[_CHORD:_ALPHA0],
                                params[3] * raw[_ALPHA0:]])

    def angles(self, phase, params):
        """``(yaw, roll, pitch)`` (rad) of every segment, ``(3, N, *phase.shape)``."""
        return self.channels(phase, params)[3:6]

    def channel_rates(self, phase, params):
        """Channels and their first and second time derivatives (nested ``jax.jvp``)."""
        return phase_rates(lambda x: self.channels(x, params), phase, self.frequency(params))

    def motion(self, phase, params) -> WingMotion:
        """Orientation, angular velocity and acceleration (G), reference-point motion (S), scales, α₀."""
        a, da, dda = self.channel_rates(phase, params)
        ang, rate, acc = a[3:6], da[3:6], dda[3:6]
        cos_a, sin_a = jnp.cos(ang), jnp.sin(ang)
        omega, domega = jax.jvp(segment_omega_trig, (cos_a, sin_a, rate),
                                (-sin_a * rate, cos_a * rate, acc))
        r = segment_rotation_trig(cos_a, sin_a)
        extra = (1,) * jnp.ndim(phase)
        return WingMotion(
            r, omega, domega, translation_s=a[0:3], velocity_s=da[0:3],
            acceleration_s=dda[0:3],
            chord_scale=a[_CHORD] / self.reference_chord.reshape((-1,) + extra),
            width_scale=a[_WIDTH] / self.reference_width.reshape((-1,) + extra),
            alpha0=a[_ALPHA0],
        )

    def check_params(self, params, where: str = "kinematics") -> None:
        params = np.asarray(params, dtype=float)
        if not np.all(np.isfinite(params)):
            raise ValueError(f"{where}: parameters must be finite, got "
                             f"{dict(zip(PARAM_NAMES, params.tolist(), strict=True))}")
        if params[0] <= 0:
            raise ValueError(f"{where}: frequency_hz must be positive, got {params[0]}")

    def check(self, where: str = "segments", n: int = 256) -> None:
        """``ValueError`` for non-finite coefficients or a chord or width not positive on the cycle."""
        coef = np.asarray(self.coefficients, dtype=float)
        if coef.ndim != 3 or coef.shape[1] != len(CHANNELS) or coef.shape[2] % 2 != 1:
            raise ValueError(f"{where}: coefficients must have shape (N, 9, 2H + 1), "
                             f"got {coef.shape}")
        bad = ~np.all(np.isfinite(coef), axis=2)
        if bad.any():
            i, k = np.argwhere(bad)[0]
            raise ValueError(f"{where}: segment {i}, channel {CHANNELS[k]} has non-finite "
                             f"Fourier coefficients")
        values = np.tensordot(coef, fourier_basis(np.arange(n) / n, n_harmonics(coef)), axes=1)
        for k in (_CHORD, _WIDTH):
            i, j = np.unravel_index(np.argmin(values[:, k]), values[:, k].shape)
            if not values[i, k, j] > 0:
                raise ValueError(f"{where}: segment {i}: {CHANNELS[k]} must stay positive over "
                                 f"the cycle, its series reaches {values[i, k, j]:.4g} m at "
                                 f"phase {j / n:.3f}")
        for name in ("reference_chord", "reference_width"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (coef.shape[0],) or not np.all(np.isfinite(v) & (v > 0)):
                raise ValueError(f"{where}: {name} must be {coef.shape[0]} positive lengths, "
                                 f"got {v}")
