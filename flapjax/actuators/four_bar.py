"""Four-bar linkage (crank-rocker) from a motor's crank to the wing's stroke, SPEC §3.3.

Ground link ``l0`` from the crank pivot O to the rocker pivot at ``(l0, 0)``;
crank ``l1`` at angle ``θ_l``, coupler ``l2`` at ``α_l``, rocker ``l3`` at
``φ_r`` (rad, from the ground line).  Closure::

    l1 cos θ_l + l2 cos α_l = l0 + l3 cos φ_r
    l1 sin θ_l + l2 sin α_l = l3 sin φ_r

The wing's stroke angle is the rocker angle less the mounting angle,
``φ = φ_r − mount``.

*Forward* (``θ_l → φ_r``): with ``P`` the crank tip seen from the rocker pivot,
``P·(cos φ_r, sin φ_r) = (|P|² + l3² − l2²)/(2 l3)``, so
``φ_r = atan2(P_y, P_x) + b·arccos(…/|P|)`` on assembly branch ``b = ±1``.
*Inverse* (``φ_r → θ_l``): with ``R`` the rocker tip seen from O,
``R·(cos θ_l, sin θ_l) = (|R|² + l1² − l2²)/(2 l1)`` — the quadratic in
``tan(θ_l/2)`` of the SPEC, written as ``atan2 ± arccos`` (the same two roots,
without the pole where its leading coefficient vanishes).  Over one crank turn
the rocker goes out and back, once on each root: :meth:`FourBar.crank_angle`
picks the root whose ``dφ_r/dθ_l`` has the sign of the stroke rate (the crank
turning forward), and :func:`unwrap` makes a sampled crank angle continuous
across 2π.

A crank-rocker needs Grashof's condition with the crank shortest
(``s + l ≤ p + q``); a linkage that cannot close over the whole crank turn is
rejected with the lengths named.  Lengths in m, angles in rad.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np


def check_lengths(l0, l1, l2, l3) -> None:
    """``ValueError`` unless the lengths form a crank-rocker with the crank ``l1`` turning fully."""
    lengths = np.asarray([l0, l1, l2, l3], dtype=float)
    if not np.all(np.isfinite(lengths)) or np.any(lengths <= 0):
        raise ValueError(f"four-bar lengths must be positive and finite, got "
                         f"l0, l1, l2, l3 = {lengths.tolist()} m")
    s, longest = lengths.min(), lengths.max()
    if lengths[1] != s or s + longest > lengths.sum() - s - longest:
        raise ValueError(
            "four-bar linkage cannot close over a whole crank turn: a crank-rocker needs the "
            "crank l1 shortest and s + l <= p + q (Grashof); got l0, l1, l2, l3 = "
            f"{lengths.tolist()} m (s + l = {s + longest:.6g}, p + q = "
            f"{lengths.sum() - s - longest:.6g})")


class FourBar(eqx.Module):
    """Crank-rocker lengths (m), mounting angle of the wing on the rocker (rad), branch ±1."""

    l0: float
    l1: float
    l2: float
    l3: float
    mount: float = 0.0
    branch: int = eqx.field(static=True, default=1)

    def __check_init__(self):
        if self.branch not in (1, -1):
            raise ValueError(f"four-bar branch must be +1 or -1, got {self.branch!r}")
        if not any(isinstance(x, jax.core.Tracer) for x in (self.l0, self.l1, self.l2, self.l3)):
            check_lengths(self.l0, self.l1, self.l2, self.l3)

    def rocker_angle(self, crank):
        """Rocker angle ``φ_r`` (rad) at crank angle ``θ_l`` (forward kinematics)."""
        px, py = self.l1 * jnp.cos(crank) - self.l0, self.l1 * jnp.sin(crank)
        rho2 = px * px + py * py
        c = (rho2 + self.l3**2 - self.l2**2) / (2.0 * self.l3 * jnp.sqrt(rho2))
        return jnp.arctan2(py, px) + self.branch * jnp.arccos(c)

    def stroke(self, crank):
        """Wing stroke angle ``φ = φ_r − mount`` (rad, wrapped to (−π, π]) at crank angle ``θ_l``."""
        return _wrap(self.rocker_angle(crank) - self.mount)

    def stroke_rates(self, crank, crank_rate, crank_acc):
        """``(φ, φ̇, φ̈)`` from the crank's angle, rate and acceleration (chain rule by jvp)."""
        def first(x):
            return jax.jvp(self.stroke, (x,), (jnp.ones_like(x),))

        (phi, g1), (_, g2) = jax.jvp(first, (crank,), (jnp.ones_like(crank),))
        return phi, g1 * crank_rate, g1 * crank_acc + g2 * crank_rate**2

    def ratio(self, crank):
        """Transmission ``dφ/dθ_l`` and its derivative ``d²φ/dθ_l²``."""
        def first(x):
            return jax.jvp(self.stroke, (x,), (jnp.ones_like(x),))[1]

        return jax.jvp(first, (crank,), (jnp.ones_like(crank),))

    def crank_roots(self, stroke):
        """Both crank angles (wrapped to (−π, π]) that put the wing at ``stroke`` φ."""
        phi_r = stroke + self.mount
        rx, ry = self.l0 + self.l3 * jnp.cos(phi_r), self.l3 * jnp.sin(phi_r)
        r = jnp.sqrt(rx * rx + ry * ry)
        d = (r * r + self.l1**2 - self.l2**2) / (2.0 * self.l1 * r)
        base, half = jnp.arctan2(ry, rx), jnp.arccos(jnp.clip(d, -1.0, 1.0))
        return _wrap(base + half), _wrap(base - half)

    def crank_angle(self, stroke, rate_sign):
        """The crank angle of ``stroke`` on the root where the stroke moves with sign ``rate_sign``."""
        a, b = self.crank_roots(stroke)
        ga = self.ratio(a)[0]
        return jnp.where(jnp.sign(ga) == jnp.sign(rate_sign), a, b)

    def extremes(self):
        """``((θ_min, φ_min), (θ_max, φ_max))``: crank and stroke angles at the two stroke reversals.

        The rocker reverses where crank and coupler are in line, the rocker tip at
        ``l2 + l1`` (extended) or ``l2 − l1`` (folded) from O along the crank; each
        gives ``cos θ_l`` in closed form, and of ``±θ_l`` the one whose assembly
        (this branch) puts the tip there.  NumPy, set-up time.
        """
        l0, l1, l2, l3 = (float(x) for x in (self.l0, self.l1, self.l2, self.l3))
        found = []
        for d, k in ((l2 + l1, 1.0), (l2 - l1, -1.0)):
            x = np.arccos(np.clip(k * (d * d + l0**2 - l3**2) / (2 * d * l0), -1.0, 1.0))
            for crank in (x, -x):
                phi_r = _rocker_np(l0, l1, l2, l3, self.branch, crank)
                tip = np.hypot(l0 + l3 * np.cos(phi_r), l3 * np.sin(phi_r))
                if abs(tip - d) < 1e-9 * l0:
                    found.append((float(crank), float(np.angle(np.exp(1j * (phi_r - float(self.mount)))))))
                    break
        if len(found) != 2:
            raise ValueError(f"four-bar l0, l1, l2, l3 = {[l0, l1, l2, l3]} m: stroke reversals "
                             "not found (the linkage does not close as a crank-rocker)")
        found.sort(key=lambda e: e[1])
        return found[0], found[1]

    def range(self):
        """``(φ_min, φ_max)`` of the stroke over a crank turn."""
        (_, lo), (_, hi) = self.extremes()
        return lo, hi


def _rocker_np(l0, l1, l2, l3, branch, crank):
    """:meth:`FourBar.rocker_angle` in NumPy (set-up time)."""
    px, py = l1 * np.cos(crank) - l0, l1 * np.sin(crank)
    rho = np.hypot(px, py)
    return np.arctan2(py, px) + branch * np.arccos(
        np.clip((rho * rho + l3**2 - l2**2) / (2 * l3 * rho), -1.0, 1.0))


def _wrap(x):
    return jnp.arctan2(jnp.sin(x), jnp.cos(x))


def unwrap(crank_samples):
    """A sampled crank angle made continuous across ±π (adds multiples of 2π)."""
    return jnp.unwrap(jnp.asarray(crank_samples))


def check_stroke(bar: FourBar, stroke) -> None:
    """``ValueError`` naming the value where a concrete ``stroke`` lies outside the linkage's range."""
    lo, hi = bar.range()
    s = np.asarray(stroke, dtype=float)
    bad = np.flatnonzero((s < lo - 1e-12) | (s > hi + 1e-12))
    if bad.size:
        raise ValueError(f"stroke angle {s.ravel()[bad[0]]:.6g} rad is outside the four-bar's "
                         f"range [{lo:.6g}, {hi:.6g}] rad: no crank angle reaches it")


def design(amplitude: float, l0: float, l3: float) -> FourBar:
    """The crank-rocker with ground ``l0`` and rocker ``l3`` whose stroke swings ``±amplitude``.

    The coupler obeys ``l2² = l0² + l1² − l3²``: the crank is in line with the
    coupler (the stroke extremes) at crank angles exactly ``π`` apart (both rocker-tip
    positions on one ray from O: ``(l2 + l1)(l2 − l1) = l0² − l3²``), so a crank
    turning at constant speed spends equal times on the two half-strokes (no
    quick return) and the split cycle maps onto the crank as a change of speed
    between its two half-turns.  The crank length ``l1`` is found by bisection
    on the swing; the mounting angle centres the swing on ``φ = 0``.
    """
    if not 0 < amplitude < np.pi / 2:
        raise ValueError(f"four-bar stroke amplitude must lie in (0, π/2), got {amplitude!r} rad")
    if not (l0 > l3 > 0):
        raise ValueError(f"four-bar design needs ground l0 > rocker l3 > 0, got {l0!r}, {l3!r} m")

    def bar(l1, mount=0.0):
        return FourBar(l0=l0, l1=l1, l2=float(np.sqrt(l0**2 + l1**2 - l3**2)), l3=l3, mount=mount)

    def half_swing(l1):
        (_, a), (_, c) = bar(l1).extremes()
        return 0.5 * (c - a), 0.5 * (a + c)

    lo, hi = 1e-6 * l3, l3 * (1 - 1e-9)
    if half_swing(hi)[0] < amplitude:
        raise ValueError(f"no crank-rocker with l0, l3 = {l0}, {l3} m swings ±{amplitude} rad "
                         f"(largest: ±{half_swing(hi)[0]:.6g} rad)")
    for _ in range(64):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if half_swing(mid)[0] < amplitude else (lo, mid)
    l1 = 0.5 * (lo + hi)
    return bar(l1, half_swing(l1)[1])
