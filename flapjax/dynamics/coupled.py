"""Surfaces driven by actuators: member motions from actuator states, coupled accelerations.

State layout (after the body's 13 rigid states, :mod:`flapjax.dynamics.rigid_body`):
for each actuator of ``vehicle.actuators`` in order, the states of the first
member of its surface, then of the second (if the surface is paired).

Member motion
    The surface's kinematics family gives ``(φ, θ, α)`` and their rates at the
    member's phase; each actuator on the surface replaces its coordinate by
    its state ``(q, q̇)`` and acceleration ``q̈``.

Coupled accelerations (free flight)
    The unknowns ``a = (v̇, ω̇, q̈_1 … q̈_n)`` — body accelerations and the
    accelerations of every *inertial* coordinate (:mod:`flapjax.actuators.base`)
    — satisfy the body's Newton–Euler equations
    (:func:`flapjax.dynamics.wings.newton_euler_residual`) and, per inertial
    coordinate with hinge axis ``e`` (``∂Ω/∂q̇``, B), the wing's Euler equation
    about its moving hinge point H projected on ``e``::

        G(a) = e · (J_H α_w + ω_w × J_H ω_w + s × a_H − M_aero,H − s × g_b),
        ω_w = ω + Ω,   α_w = ω̇ + Ω̇ + ω × Ω,
        a_H = v̇ + ω × v + ω̇ × h + ω × (ω × h),

    (``J_H``, ``s`` the member's inertia and first moment about H, ``Ω``,
    ``Ω̇`` its rates relative to the body, ``h`` the hinge, ``g_b`` gravity),
    through the actuator's ``field``: ``q̈ = (load.force + τ)/load.inertia``
    with ``load.force = −G`` at ``q̈ = 0`` and ``load.inertia = e·J_H e``.
    The hinge therefore feels the body's rotation and acceleration.  Every
    term is affine in ``a``, so the system's matrix is the exact Jacobian
    (``jax.jacfwd``) and one linear solve gives ``a``.

With the body held in steady motion (tethered: ``v̇ = ω̇ = 0``, constant
``v``, ``ω``) only the coordinate rows remain: :func:`tethered_rates`.
A second member is evaluated with the first-member formula in the paired
world (body state, accelerations and gravity mapped by the pairing).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from flapjax.actuators import COORDINATES, Load
from flapjax.aero.blade_element import has_apparent_mass
from flapjax.aero.unsteady import pitch_inertia_correction
from flapjax.aero.wrench import (
    aero_state_equilibrium,
    aero_state_rate,
    member_sum,
    paired_state,
    stack_members,
    stroke_wrench,
    to_body,
)
from flapjax.dynamics.wings import wing_mass_properties
from flapjax.frames import PAIR_PHASE, pair_pseudovector, pair_vector
from flapjax.kinematics.base import motion_from_angles, relative_omega_g


def layout(vehicle):
    """``[(actuator, member, start)]`` of the actuator states, in state-vector order."""
    out, start = [], 0
    for act in vehicle.actuators:
        for member in range(2 if vehicle.surfaces[act.surface].paired else 1):
            out.append((act, member, start))
            start += act.size
    return out


def actuator_size(vehicle) -> int:
    """Actuator states (all actuators, all members)."""
    return sum(act.size for act, _, _ in layout(vehicle))


def aero_layout(vehicle):
    """``[(surface index, member, start, n_strips, size)]`` of the unsteady strip states
    (:mod:`flapjax.aero.unsteady`), after the actuator states, in state-vector order."""
    out, start = [], actuator_size(vehicle)
    for k, s in enumerate(vehicle.surfaces):
        if s.aero.unsteady is None:
            continue
        n, size = int(s.planform.r.shape[0]), s.aero.unsteady.size
        for member in range(2 if s.paired else 1):
            out.append((k, member, start, n, size))
            start += n * size
    return out


def state_size(vehicle) -> int:
    """Actuator states, then the unsteady aero states."""
    return actuator_size(vehicle) + sum(n * size for *_, n, size in aero_layout(vehicle))


def state_names(vehicle) -> tuple[str, ...]:
    side = ("left", "right")
    acts = tuple(f"{vehicle.surfaces[a.surface].name}_{a.coordinate}_{n}_{side[m]}"
                 for a, m, _ in layout(vehicle) for n in a.state_names)
    aero = tuple(f"{vehicle.surfaces[k].name}_wagner{j}_strip{i}_{side[m]}"
                 for k, m, _, n, size in aero_layout(vehicle) for i in range(n) for j in range(size))
    return acts + aero


def aero_states(vehicle, z):
    """``{(surface index, member): (n_strips, size)}`` of the unsteady states in ``z``."""
    return {(k, m): z[start:start + n * size].reshape(n, size)
            for k, m, start, n, size in aero_layout(vehicle)}


def aero_equilibrium(vehicle, motions, v_b=None, w_b=None):
    """Every unsteady state at its steady-motion value for ``motions`` (state order, flat)."""
    parts = []
    for k, m, _, _, _ in aero_layout(vehicle):
        s = vehicle.surfaces[k]
        vb, wb = (v_b, w_b) if m == 0 else paired_state(s.pairing, v_b, w_b)
        parts.append(aero_state_equilibrium(s, motions[k][m], vb, wb).reshape(-1))
    return jnp.concatenate(parts) if parts else jnp.zeros(0)


def aero_rates(vehicle, motions, z, v_b=None, w_b=None):
    """``ẋ`` of every unsteady state, concatenated in state order; ``motions`` per surface and
    member (first-member formula each), the body in motion ``(v_b, w_b)`` (``None``: at rest)."""
    states = aero_states(vehicle, z)
    parts = []
    for k, m, _, _, _ in aero_layout(vehicle):
        s = vehicle.surfaces[k]
        vb, wb = (v_b, w_b) if m == 0 else paired_state(s.pairing, v_b, w_b)
        parts.append(aero_state_rate(s, motions[k][m], states[(k, m)], vb, wb).reshape(-1))
    return jnp.concatenate(parts) if parts else jnp.zeros(0)


def _member_world(pairing, member, *vectors):
    """Polar vectors as the member's first-member formula sees them."""
    return vectors if member == 0 else tuple(pair_vector(pairing, x) for x in vectors)


def _member_rates(pairing, member, *pseudo):
    return pseudo if member == 0 else tuple(pair_pseudovector(pairing, x) for x in pseudo)


def commands(vehicle, t, u, z):
    """Per actuator slot: ``(actuator, member, z_slot, command)``."""
    p = vehicle.controls.wing_params(u)
    f = 1.0 / vehicle.period(u)
    out = []
    for act, member, start in layout(vehicle):
        s = vehicle.surfaces[act.surface]
        lag = PAIR_PHASE[s.pairing] / f if member else 0.0
        out.append((act, member, z[start:start + act.size], act.command(t + lag, act.take(p[member]))))
    return out


def member_motions(vehicle, t, u, slots, qdd):
    """Motions of every surface's members (first-member formula each), actuators applied.

    ``slots``: :func:`commands`; ``qdd``: the driven coordinates' accelerations, one per slot.
    """
    p = vehicle.controls.wing_params(u)
    f = 1.0 / vehicle.period(u)
    out = []
    for k, s in enumerate(vehicle.surfaces):
        members = range(2 if s.paired else 1)
        phase = jnp.stack([t * f + (PAIR_PHASE[s.pairing] if m else 0.0) for m in members])
        params = jnp.stack([s.take(p[m]) for m in members])
        a, da, dda = jax.vmap(s.kinematics.angle_rates)(phase, params)  # (members, 3) each
        for (act, m, z, _), acc in zip(slots, qdd, strict=True):
            if act.surface == k:
                i = act.index
                a, da, dda = a.at[m, i].set(z[0]), da.at[m, i].set(z[1]), dda.at[m, i].set(acc)
        motion = jax.vmap(motion_from_angles)(a, da, dda)  # the members as one evaluation
        out.append(tuple((jax.tree_util.tree_map(lambda x, m=m: x[m], motion), a[m])
                         for m in members))
    return tuple(out)


def hinge_axis_b(surface, motion, angles, index):
    """``e = ∂Ω/∂q̇`` of coordinate ``index``, in B (unit vector)."""
    unit = jnp.zeros(3).at[index].set(1.0)
    return surface.R_bs @ motion.R_sg @ relative_omega_g(angles, unit)


def added_mass_inertia(surface, index):
    """Added-mass inertia (kg·m²) of the pitch coordinate: ``(π/4) ρ Σ c² Δr x_h²``.

    The added-mass force of :mod:`flapjax.aero.blade_element` acts at the half
    chord, ``x_h = (x̂₀ − ½) c`` from the pitch axis, and its normal acceleration
    holds ``α̈ x_h``: the pitch row's coefficient of ``α̈`` gains this term (zero
    for the other coordinates, whose accelerations the force does not see
    directly, or without added mass).
    """
    if not has_apparent_mass(surface.aero) or COORDINATES[index] != "pitch":
        return 0.0
    wing = surface.planform
    x_h = (wing.pitch_axis - 0.5) * wing.chord
    out = 0.25 * jnp.pi * surface.aero.rho * jnp.sum(wing.chord**2 * wing.width * x_h**2)
    if surface.aero.unsteady is not None:  # Theodorsen's moment beyond the added-mass force's
        out = out + pitch_inertia_correction(wing, surface.aero.rho)
    return out


def hinge_equation(surface, motion, angles, index, v, w, dv, dw, g_b, aero_state=None):
    """``(G, e·J_H e + added-mass inertia)`` of the module docstring for one member
    (first-member world): ``G`` is affine in the coordinate's own acceleration with that slope."""
    wm = wing_mass_properties(surface.planform, surface.mass)
    R = surface.R_bs @ motion.R_sg
    e = hinge_axis_b(surface, motion, angles, index)
    J, s = R @ wm.inertia_g @ R.T, R @ wm.first_moment_g
    om, dom = R @ motion.omega_g, R @ motion.domega_g
    ww = w + om
    aw = dw + dom + jnp.cross(w, om)
    h = surface.hinge_b
    a_h = dv + jnp.cross(w, v) + jnp.cross(dw, h) + jnp.cross(w, jnp.cross(w, h))
    m_aero = surface.R_bs @ stroke_wrench(surface, motion, v, w, aero_state)[3:]
    g = J @ aw + jnp.cross(ww, J @ ww) + jnp.cross(s, a_h) - m_aero - jnp.cross(s, g_b)
    return e @ g, e @ J @ e + added_mass_inertia(surface, index)


def slot_rows(vehicle, t, u, slots, qdd, motions, v, w, dv, dw, g_b, aero=None):
    """Residual ``q̈ − field(…)[1]`` of every inertial slot (kinematic slots: none);
    ``aero``: :func:`aero_states` (unsteady surfaces).  The two members of one actuator
    are one ``vmap``ped evaluation."""
    aero = {} if aero is None else aero
    inputs, groups = {}, {}
    for j, (act, member, z, cmd) in enumerate(slots):
        if not act.inertial:
            continue
        s = vehicle.surfaces[act.surface]
        vm, dvm, gm = _member_world(s.pairing, member, v, dv, g_b)
        wm, dwm = _member_rates(s.pairing, member, w, dw)
        motion, angles = motions[act.surface][member]
        inputs[j] = (z, cmd, motion, angles, vm, wm, dvm, dwm, gm,
                     aero.get((act.surface, member)), qdd[j])
        groups.setdefault(id(act), (act, []))[1].append(j)
    rows = {}
    for act, js in groups.values():
        s = vehicle.surfaces[act.surface]

        def row(z, cmd, motion, angles, vm, wm, dvm, dwm, gm, a, q, act=act, s=s):
            g, inertia = hinge_equation(s, motion, angles, act.index, vm, wm, dvm, dwm, gm, a)
            # G is affine in this coordinate's own acceleration: the load excludes it
            load = Load(force=-(g - inertia * q), inertia=inertia)
            return q - act.field(t, z, cmd, load)[1]

        if len(js) == 1:
            rows[js[0]] = row(*inputs[js[0]])
        else:
            out = jax.vmap(row)(*stack_members(*(inputs[j] for j in js)))
            rows.update({j: out[k] for k, j in enumerate(js)})
    return jnp.stack([rows[j] for j in sorted(rows)]) if rows else jnp.zeros(0)


def kinematic_accelerations(t, slots):
    """``q̈`` of each slot from its field (zero placeholder for inertial slots)."""
    return [jnp.zeros(()) if act.inertial else act.field(t, z, cmd, None)[1]
            for act, _, z, cmd in slots]


def inertial_slots(slots):
    return [j for j, (act, _, _, _) in enumerate(slots) if act.inertial]


def with_slots(qdd, idx, x):
    """``qdd`` with the entries at ``idx`` replaced by those of ``x``."""
    out = list(qdd)
    for k, j in enumerate(idx):
        out[j] = x[k]
    return out


def solve_affine(residual, n):
    """``x`` with ``residual(x) = 0`` for an affine ``residual`` of ``n`` unknowns."""
    zero = jnp.zeros(n)
    r0 = residual(zero)
    return jnp.linalg.solve(jax.jacfwd(residual)(zero), -r0)


def slot_rates(t, slots, qdd):
    """``ż`` of every slot, concatenated in state order."""
    parts = [jnp.stack([z[1], acc]) if act.inertial else act.field(t, z, cmd, None)
             for (act, _, z, cmd), acc in zip(slots, qdd, strict=True)]
    return jnp.concatenate(parts) if parts else jnp.zeros(0)


def _one_per_member(vehicle, slots) -> bool:
    """One inertial coordinate per member, and added mass (if on) only on pitch coordinates,
    whose slope :func:`hinge_equation` includes: each row then decouples (see below)."""
    seen = [(a.surface, m) for a, m, _, _ in slots if a.inertial]
    return len(seen) == len(set(seen)) and not any(
        has_apparent_mass(vehicle.surfaces[a.surface].aero) and a.coordinate != "pitch"
        for a, _, _, _ in slots if a.inertial)


def tethered_accelerations(vehicle, t, z, u, v_b=None, w_b=None):
    """``(slots, q̈ per slot)`` with the body in steady motion (default at rest), no gravity.

    With the body held, members do not interact; with one inertial coordinate
    per member each ``q̈`` follows from one evaluation of its load at ``q̈ = 0``
    (the row's slope, added mass of a pitch coordinate included, is known:
    :func:`hinge_equation`); otherwise the affine system is solved.
    """
    v = jnp.zeros(3) if v_b is None else v_b
    w = jnp.zeros(3) if w_b is None else w_b
    zero = jnp.zeros(3)
    slots = commands(vehicle, t, u, z)
    qdd = kinematic_accelerations(t, slots)
    idx = inertial_slots(slots)
    if not idx:
        return slots, qdd

    aero = aero_states(vehicle, z)

    def rows(q):
        motions = member_motions(vehicle, t, u, slots, q)
        return slot_rows(vehicle, t, u, slots, q, motions, v, w, zero, zero, zero, aero)

    if _one_per_member(vehicle, slots):
        # each row is q̈_j − q̈_j(load at q̈ = 0): the row at q̈ = 0 is −q̈_j
        return slots, with_slots(qdd, idx, -rows(qdd))
    return slots, with_slots(qdd, idx, solve_affine(lambda x: rows(with_slots(qdd, idx, x)), len(idx)))


def tethered_rates(vehicle, t, z, u, v_b=None, w_b=None):
    """``ż`` of the actuator and unsteady aero states with the body in steady motion (default
    at rest), no gravity."""
    slots, qdd = tethered_accelerations(vehicle, t, z, u, v_b, w_b)
    dz = slot_rates(t, slots, qdd)
    if not aero_layout(vehicle):
        return dz
    motions = member_motions(vehicle, t, u, slots, qdd)
    motions = tuple(tuple(m for m, _ in pair) for pair in motions)
    return jnp.concatenate([dz, aero_rates(vehicle, motions, z, v_b, w_b)])


def tethered_wrench(vehicle, t, z, u, v_b=None, w_b=None):
    """Aerodynamic wrench (6,) of every surface, B about the CoM, actuator states ``z`` applied."""
    slots, qdd = tethered_accelerations(vehicle, t, z, u, v_b, w_b)
    motions = member_motions(vehicle, t, u, slots, qdd)
    aero = aero_states(vehicle, z)
    total = jnp.zeros(6)
    for j, (surface, pair) in enumerate(zip(vehicle.surfaces, motions, strict=True)):
        def side(data, vb, wb, s=surface):
            return to_body(s, stroke_wrench(s, data[0], vb, wb, data[1]))

        data = [(pair[k][0], aero.get((j, k))) for k in range(len(pair))]
        total = total + member_sum(surface, side, data, v_b, w_b)
    return total
