"""Wing mass properties and the momentum of body + wings with prescribed wing motion.

Mass model
----------
Each surface member is a thin flat plate in its ``x_g``–``y_g`` plane of mass
``surface.mass``, spread over the strips of ``surface.planform`` in proportion
to the strip area ``c_i Δr_i``.  Strip ``i`` is a uniform rectangle ``c_i × Δr_i``
centred at ``(x̂₀ − ½) c_i`` along ``x_g`` (``x̂₀`` the pitch axis, fraction of
the chord from the leading edge) and ``r_i`` along ``y_g``.  This gives the
wing's first moment ``s_g = m_w c_g`` and inertia ``J_g`` about the hinge, both
in the wing frame G (kg·m, kg·m²).

The presets' ``inertia_b`` and centre of mass count each surface member as a
point mass at its hinge.  The body alone is therefore that lumped system minus
the hinge point masses: mass ``m − Σ_k m_k``, first moment ``−Σ_k m_k h_k``
about O, inertia ``I_b − Σ_k m_k (|h_k|² 1 − h_k h_kᵀ)`` about O.  With
``wing_inertia=False`` the vehicle is the rigid lumped system; with
``wing_inertia=True`` the wings are distributed and move.

Momentum (about the body origin O, in B)
----------------------------------------
A mass element at ``ρ`` (B coordinates, relative to O) moves with inertial
velocity ``v + ω × ρ + ρ̇``, with ``ρ̇`` its velocity relative to the body.  With
the system's first moment ``S = Σ m ρ``, inertia ``I = Σ m(|ρ|² 1 − ρρᵀ)`` about
O and relative angular momentum ``h = Σ m ρ × ρ̇``::

    P = m v + ω × S + Ṡ,          H_O = S × v + I ω + h.

For a wing hinged at ``h_k`` with ``R_bg = R_bs R_sg``, ``Ω = R_bg Ω_g`` and
``Ω̇ = R_bg Ω̇_g`` (relative rates, :class:`~flapjax.kinematics.base.WingMotion`),
``s = R_bg s_g`` and ``J = R_bg J_g R_bgᵀ``::

    S_k = m_w h_k + s,   Ṡ_k = Ω × s,   S̈_k = Ω̇ × s + Ω × (Ω × s),
    I_k = J + m_w(|h_k|² 1 − h_k h_kᵀ) + 2(h_k·s) 1 − h_k sᵀ − s h_kᵀ,
    J̇ = [Ω]× J − J [Ω]×,   h_k = h_k × Ṡ_k + J Ω,   ḣ_k = h_k × S̈_k + J̇ Ω + J Ω̇.

The second wing follows from the first-wing formula by the vehicle's pairing
(``P = diag(pair_vector)``: ``S → P S``, ``I → P I P``, ``h → pair_pseudovector(h)``).

Newton–Euler in the rotating body frame, with a moving reference point O
(``dH_O/dt = M_O − v_O × P``; e.g. Greenwood, *Advanced Dynamics*, §2.4)::

    Ṗ + ω × P = F,     Ḣ_O + ω × H_O + v × P = M_O,

and, expanding ``Ṗ`` and ``Ḣ_O``, the symmetric positive-definite 6 × 6 system

    [ m 1    −[S]× ] [v̇]   [ F − ω × P − ω × Ṡ − S̈                      ]
    [ [S]×    I    ] [ω̇] = [ M_O − ω × H_O − v × P − Ṡ × v − İ ω − ḣ    ].

Gravity acts at the moving system centre of mass: ``F = m g_b``,
``M_O = S × g_b``, ``g_b = R_wbᵀ (0, 0, −g)``.  With the body held fixed the
wings' inertial reaction on it is ``−(S̈, ḣ)``, whose cycle average vanishes for
periodic wing motion.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp

from flapjax.frames import PAIR_PHASE, pair_pseudovector, pair_vector, skew


class WingMass(eqx.Module):
    """Mass ``m`` (kg), first moment ``s_g`` (kg·m) and inertia ``J_g`` about the hinge (kg·m²), in G."""

    mass: jnp.ndarray
    first_moment_g: jnp.ndarray
    inertia_g: jnp.ndarray

    @property
    def com_g(self):
        """Wing centre of mass relative to the hinge, G (m)."""
        return self.first_moment_g / self.mass


class Momentum(eqx.Module):
    """Mass-distribution terms of the whole system about O, in B (see module docstring)."""

    mass: jnp.ndarray
    S: jnp.ndarray
    dS: jnp.ndarray
    ddS: jnp.ndarray
    I: jnp.ndarray
    dI: jnp.ndarray
    h: jnp.ndarray
    dh: jnp.ndarray


def wing_mass_properties(wing, mass) -> WingMass:
    """Thin-plate mass properties of one wing (module docstring), in G about the hinge."""
    area = wing.chord * wing.width
    m_i = mass * area / jnp.sum(area)
    x_c = (wing.pitch_axis - 0.5) * wing.chord
    pos = jnp.stack([x_c, wing.r, jnp.zeros_like(wing.r)])  # (3, n)
    first = pos @ m_i
    eye = jnp.eye(3)
    point = jnp.sum(m_i * jnp.sum(pos * pos, axis=0)) * eye - (pos * m_i[None, :]) @ pos.T
    own = jnp.stack(
        [
            jnp.sum(m_i * wing.width**2),
            jnp.sum(m_i * wing.chord**2),
            jnp.sum(m_i * (wing.chord**2 + wing.width**2)),
        ]
    ) / 12.0
    return WingMass(jnp.asarray(mass, float), first, point + jnp.diag(own))


def _point_inertia(m, r):
    return m * ((r @ r) * jnp.eye(3) - jnp.outer(r, r))


def members(surface):
    """``(pairing sign vector, pseudo-vector map)`` per member: identity, then the pairing."""
    return (None,) if not surface.paired else (None, surface.pairing)


def hinges(surface):
    """The hinge positions of a surface's members relative to O, in B (m)."""
    h = surface.hinge_b
    return tuple(h if p is None else pair_vector(p, h) for p in members(surface))


def body_only(vehicle):
    """``(mass, S, I)`` of the body without its surfaces, about O in B (module docstring)."""
    mass, first, inertia = vehicle.mass, jnp.zeros(3), vehicle.inertia_b
    for surface in vehicle.surfaces:
        for h in hinges(surface):
            mass = mass - surface.mass
            first = first - surface.mass * h
            inertia = inertia - _point_inertia(surface.mass, h)
    return mass, first, inertia


def wing_terms(surface, wm: WingMass, motion):
    """``(S, Ṡ, S̈, I, İ, h, ḣ)`` of one member (first-member formula), about O in B."""
    h = surface.hinge_b
    R = surface.R_bs @ motion.R_sg
    om, dom = R @ motion.omega_g, R @ motion.domega_g
    s = R @ wm.first_moment_g
    J = R @ wm.inertia_g @ R.T
    ds = jnp.cross(om, s)
    dds = jnp.cross(dom, s) + jnp.cross(om, ds)
    eye = jnp.eye(3)

    def cross_terms(a):
        return 2.0 * (h @ a) * eye - jnp.outer(h, a) - jnp.outer(a, h)

    dJ = skew(om) @ J - J @ skew(om)
    inertia = J + _point_inertia(wm.mass, h) + cross_terms(s)
    d_inertia = dJ + cross_terms(ds)
    rel = jnp.cross(h, ds) + J @ om
    d_rel = jnp.cross(h, dds) + dJ @ om + J @ dom
    return wm.mass * h + s, ds, dds, inertia, d_inertia, rel, d_rel


def _paired(pairing, terms):
    P = jnp.diag(pair_vector(pairing, jnp.ones(3)))
    S, dS, ddS, inertia, d_inertia, rel, d_rel = terms
    pp = lambda m: pair_pseudovector(pairing, m)  # noqa: E731
    return P @ S, P @ dS, P @ ddS, P @ inertia @ P, P @ d_inertia @ P, pp(rel), pp(d_rel)


def surface_terms(surface, motions):
    """Momentum terms of a surface's members for their ``motions`` (first-member formula each)."""
    wm = wing_mass_properties(surface.planform, surface.mass)
    total = wing_terms(surface, wm, motions[0])
    if surface.paired:
        second = _paired(surface.pairing, wing_terms(surface, wm, motions[1]))
        total = tuple(a + b for a, b in zip(total, second, strict=True))
    return total


def system_momentum(vehicle, motions, wing_inertia: bool = True) -> Momentum:
    """:class:`Momentum` of body + surfaces; ``motions[k]`` the members' motions of surface k."""
    z3, z33 = jnp.zeros(3), jnp.zeros((3, 3))
    if not wing_inertia:
        return Momentum(vehicle.mass, z3, z3, z3, vehicle.inertia_b, z33, z3, z3)
    _, S_b, I_b = body_only(vehicle)
    tot = [z3, z3, z3, z33, z33, z3, z3]
    for surface, m in zip(vehicle.surfaces, motions, strict=True):
        tot = [a + b for a, b in zip(tot, surface_terms(surface, m), strict=True)]
    return Momentum(vehicle.mass, S_b + tot[0], tot[1], tot[2], I_b + tot[3], tot[4], tot[5],
                    tot[6])


def linear_momentum(mo: Momentum, v, w):
    """``P = m v + ω × S + Ṡ`` (B, kg·m/s)."""
    return mo.mass * v + jnp.cross(w, mo.S) + mo.dS


def angular_momentum(mo: Momentum, v, w):
    """``H_O = S × v + I ω + h`` (B, about O, kg·m²/s)."""
    return jnp.cross(mo.S, v) + mo.I @ w + mo.h


def _newton_euler(mo: Momentum, v, w, force, moment):
    """``(mass matrix (6, 6), right-hand side (6,))`` of the module docstring's system."""
    P = linear_momentum(mo, v, w)
    H = angular_momentum(mo, v, w)
    rhs_f = force - jnp.cross(w, P) - jnp.cross(w, mo.dS) - mo.ddS
    rhs_m = (moment - jnp.cross(w, H) - jnp.cross(v, P) - jnp.cross(mo.dS, v)
             - mo.dI @ w - mo.dh)
    sk = skew(mo.S)
    top = jnp.concatenate([mo.mass * jnp.eye(3), -sk], axis=1)
    bottom = jnp.concatenate([sk, mo.I], axis=1)
    return jnp.concatenate([top, bottom], axis=0), jnp.concatenate([rhs_f, rhs_m])


def accelerations(mo: Momentum, v, w, force, moment):
    """Solve the Newton–Euler system of the module docstring for ``(v̇, ω̇)`` (B)."""
    matrix, rhs = _newton_euler(mo, v, w, force, moment)
    acc = jnp.linalg.solve(matrix, rhs)
    return acc[:3], acc[3:]


def newton_euler_residual(mo: Momentum, v, w, dv, dw, force, moment):
    """Residual (6,) of the Newton–Euler system at body accelerations ``(v̇, ω̇)``."""
    matrix, rhs = _newton_euler(mo, v, w, force, moment)
    return matrix @ jnp.concatenate([dv, dw]) - rhs


def prescribed_motions(vehicle, t, u):
    """Every surface's members' :class:`WingMotion` at time ``t`` (first-member formula each)."""
    p1, p2 = vehicle.controls.wing_params(u)
    f = 1.0 / vehicle.period(u)
    out = []
    for s in vehicle.surfaces:
        first = s.kinematics.motion_at_time(t, s.take(p1))
        second = (s.kinematics.motion_at_time(t + PAIR_PHASE[s.pairing] / f, s.take(p2))
                  if s.paired else None)
        out.append((first, second))
    return tuple(out)


def inertial_wrench(vehicle, t, u):
    """Wings' inertial reaction on a body held fixed, ``−(S̈, ḣ)`` (6,), B about O (N, N·m)."""
    mo = system_momentum(vehicle, prescribed_motions(vehicle, t, u))
    return -jnp.concatenate([mo.ddS, mo.dh])
