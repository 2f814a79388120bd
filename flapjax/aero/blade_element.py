"""Quasi-steady blade-element forces on one wing, in the wing frame G.

Each strip ``i`` is represented by its pitch-axis point ``(0, r_i, 0)_g``.  Its
velocity relative to still air, in G, is

    U_i = R_bgᵀ (v_b + ω_b × (h_b + R_bg p_i)) + Ω_g × p_i,

with ``h_b`` the hinge, ``Ω_g`` the wing's angular velocity relative to the
body; only the chordwise-plane components ``U_c = U·x_g`` (towards the leading
edge) and ``U_n = U·z_g`` are kept.  Per strip (``q = ½ ρ c Δr |U|``):

* translational: ``f = q [C_L(α) (−U_n, U_c) − C_D(α) (U_c, U_n)]`` in
  ``(x_g, z_g)``, with the signed angle of attack ``α = atan2(−U_n, U_c)``;
* rotational (Kramer): ``f_n = C_rot ρ α̇ |U| c² Δr``, ``C_rot = π(0.75 − x̂₀)``,
  ``α̇ = −Ω_y`` the pitch rate that raises α;
* added mass (switch): ``f_n = −(π/4) ρ c² Δr · d/dt(U_n)`` at the half chord,
  the time derivative of the normal velocity seen in the wing frame
  (Sane & Dickinson's form);
* rotational damping (``AeroModel.rotational_damping = C_rd``, default 0;
  Whitney & Wood 2010): a chord point at ``x`` from the pitch axis (``x_g``,
  towards the leading edge) moves normal to the chord at ``v = −Ω_y x``
  and feels the pressure ``−½ ρ C_rd |v| v``; per strip this gives
  ``f_n = ½ ρ C_rd Ω_y|Ω_y| c³ Δr k₂`` and, about the pitch axis,
  ``M_y = −½ ρ C_rd Ω_y|Ω_y| c⁴ Δr k₃`` with ``k₂ = (x̂₀³ − (1 − x̂₀)³)/3``,
  ``k₃ = (x̂₀⁴ + (1 − x̂₀)⁴)/4`` (``x̂₀`` the pitch axis from the leading edge,
  ``Ω_y`` the wing's total angular velocity about its span).

An optional induced-velocity model ``AeroModel.inflow`` (e.g.
:class:`flapjax.aero.inflow.MomentumInflow`) gives each strip an induced air
velocity ``v_i`` along ``−z_s``; the strip then moves relative to the air with
``U + v_i z_s``.  Only the general strip path includes it.

A wing whose motion carries the optional fields of
:class:`~flapjax.kinematics.base.WingMotion` (articulated segments:
:mod:`flapjax.kinematics.segments`) has one frame per strip (``R_sg`` of shape
``(3, 3, n)``): :func:`segment_loads` evaluates each strip in its own frame,
about its own moving reference point ``d_i`` (velocity ``v_h + ω_b × d_i + ḋ_i``
in S), with chords and widths scaled and the zero-lift angle ``α₀,i(t)`` handed
to the coefficient model.

Translational and rotational forces act at the centre of pressure
(quarter chord unless the model gives ``x̂_cp(α)``), added mass at the half
chord.  Functions return the force in G (its spanwise component ``F·y_g`` is
zero: every force lies in the chordwise plane) and the moment about the hinge in G.

The *factorised* path is exact when the body is at rest: then ``U_i = r_i û``,
every strip sees the same α, and the span sums collapse onto planform moments
``S_jk = Σ r^j c^k Δr`` (see :meth:`flapjax.geometry.planform.Wing.moment`).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from flapjax.aero import unsteady
from flapjax.aero.coefficients import AbstractCoefficients
from flapjax.geometry.planform import Wing
from flapjax.kinematics.base import WingMotion

_TINY = 1e-300


class QuarterChord(eqx.Module):
    """Centre of pressure fixed at a chord fraction from the leading edge."""

    position: float = 0.25

    def __call__(self, a):
        return self.position + 0.0 * a


class LinearCentreOfPressure(eqx.Module):
    """``x̂_cp = offset + slope · a`` with ``a`` the acute angle of attack (rad).

    RoboBee (Dickson et al.; Whitney & Wood): offset 0.05, slope 0.82/π.
    """

    offset: float = 0.05
    slope: float = 0.82 / jnp.pi

    def __call__(self, a):
        return self.offset + self.slope * a


class AeroModel(eqx.Module):
    """Coefficient model, air density (kg/m³), centre of pressure and switches."""

    coefficients: AbstractCoefficients
    rho: float = 1.225
    centre_of_pressure: eqx.Module = QuarterChord()
    rotational: bool = eqx.field(static=True, default=True)
    added_mass: bool = eqx.field(static=True, default=False)
    rotational_damping: float = 0.0  # C_rd of the pitch-rate damping pressure (module docstring)
    # induced-velocity model: ``induced_velocity(wing, aero, R_sg, omega_g, hinge_v_s)``
    # -> (n,) m/s along -z_s per strip; None = no inflow
    inflow: eqx.Module | None = None
    # unsteady strip model (:class:`flapjax.aero.unsteady.Wagner`); None = quasi-steady
    unsteady: eqx.Module | None = None


def _damped(aero) -> bool:
    """Whether the model has a rotational-damping term (a concrete zero skips it)."""
    c = aero.rotational_damping
    return not (isinstance(c, int | float) and c == 0.0)


def safe_norm2(x, y):
    """``sqrt(x² + y²)`` with a zero (not NaN) gradient at the origin."""
    s = x * x + y * y
    pos = s > _TINY
    return jnp.where(pos, jnp.sqrt(jnp.where(pos, s, 1.0)), 0.0)


def safe_angle(u_c, u_n):
    """Signed angle of attack ``atan2(−U_n, U_c)``, gradient-safe at ``U = 0`` (gives 0)."""
    pos = u_c * u_c + u_n * u_n > _TINY
    return jnp.arctan2(jnp.where(pos, -u_n, 0.0), jnp.where(pos, u_c, 1.0))


def acute_angle(alpha):
    """Angle between flow and chord line in ``[0, π/2]`` for a signed ``α ∈ [-π, π]``."""
    a = jnp.abs(alpha)
    return jnp.where(a > jnp.pi / 2, jnp.pi - a, a)


def _strip_translational(aero, u_c, u_n, speed, alpha0=None):
    """Per unit ``½ρ c Δr``: translational force ``(f_c, f_n)`` and the angle."""
    alpha = safe_angle(u_c, u_n)
    if alpha0 is None:
        c_l, c_d = aero.coefficients(alpha)
    else:
        c_l, c_d = aero.coefficients.cambered(alpha, alpha0)
    f_c = speed * (-c_l * u_n - c_d * u_c)
    f_n = speed * (c_l * u_c - c_d * u_n)
    return f_c, f_n, alpha


def damping_factors(pitch_axis):
    """``(k₂, k₃)``: chord integrals ``∫ ξ|ξ| dξ`` and ``∫ |ξ|³ dξ`` over the chord, ``ξ`` from the axis."""
    lead, trail = pitch_axis, 1.0 - pitch_axis
    return (lead**3 - trail**3) / 3.0, (lead**4 + trail**4) / 4.0


def damping_pressure(aero: AeroModel, omega_y):
    """``½ ρ C_rd Ω_y|Ω_y|``: the pitch-rate damping pressure per unit (chord distance)²."""
    return 0.5 * aero.rho * aero.rotational_damping * omega_y * jnp.abs(omega_y)


def rotational_damping(wing: Wing, aero: AeroModel, omega_y):
    """Per strip ``(f_n, M_y)`` of the pitch-rate damping pressure (module docstring)."""
    k2, k3 = damping_factors(wing.pitch_axis)
    q = damping_pressure(aero, omega_y)
    c, dr = wing.chord, wing.width
    return q * k2 * c**3 * dr, -q * k3 * c**4 * dr


def strip_flow(wing: Wing, aero: AeroModel, m: WingMotion, hinge_v_s, w_s):
    """``(u_c, u_n, omega, v_hinge, w_g)``: the strips' chordwise-plane velocity (inflow
    included), the wing's total angular velocity, the hinge velocity and body rate, all in G."""
    R = m.R_sg
    w_g = R.T @ w_s
    omega = w_g + m.omega_g  # total wing angular velocity, G
    v_hinge = R.T @ hinge_v_s
    r = wing.r
    u_c = v_hinge[0] - r * omega[2]
    u_n = v_hinge[2] + r * omega[0]
    if aero.inflow is not None:
        v_i = aero.inflow.induced_velocity(wing, aero, R, omega, hinge_v_s)
        u_c, u_n = u_c + v_i * R[2, 0], u_n + v_i * R[2, 2]  # + v_i z_s, in G
    return u_c, u_n, omega, v_hinge, w_g


def added_mass_force(wing: Wing, aero: AeroModel, m: WingMotion, v_hinge, w_g):
    """Per strip ``(f_n, x_h)``: the added-mass force at the half chord and its offset from the axis."""
    r, c, dr = wing.r, wing.chord, wing.width
    x_h = (wing.pitch_axis - 0.5) * c
    p = jnp.stack([x_h, r, jnp.zeros_like(r)])  # (3, n) half-chord points, G
    # d/dt of the G-frame velocity of the points, the body moving steadily:
    # d/dt U_g = -Ω×v_h - Ω×(w_g×p) + w_g×(Ω×p) + Ω̇×p  (Ω relative to the body)
    om, dom = m.omega_g[:, None], m.domega_g[:, None]
    cross = lambda a, b: jnp.cross(a, b, axis=0)
    rate = (
        -cross(om, jnp.broadcast_to(v_hinge[:, None], p.shape))
        - cross(om, cross(w_g[:, None], p))
        + cross(w_g[:, None], cross(om, p))
        + cross(dom, p)
    )
    return -0.25 * jnp.pi * aero.rho * c**2 * dr * rate[2], x_h


def has_apparent_mass(aero: AeroModel) -> bool:
    """Whether the added-mass force is on: the switch, or an unsteady model with apparent mass."""
    return bool(aero.added_mass) or (aero.unsteady is not None and aero.unsteady.apparent_mass)


def strip_forces(wing: Wing, aero: AeroModel, m: WingMotion, hinge_v_s, w_s, aero_state=None):
    """General strip path for a body in steady motion.

    ``hinge_v_s``: velocity of the hinge point due to the body's motion, and
    ``w_s``: body angular velocity, both in the stroke-plane frame S.
    ``aero_state``: the strips' unsteady states (n, size) where ``aero.unsteady``
    is set (``None``: their steady values, :func:`unsteady_forces`).
    Returns ``(F_g, M_g)``: force and moment about the hinge, wing frame.
    """
    u_c, u_n, omega, v_hinge, w_g = strip_flow(wing, aero, m, hinge_v_s, w_s)
    speed = safe_norm2(u_c, u_n)
    if aero.unsteady is not None:
        return unsteady_forces(wing, aero, m, (u_c, u_n, omega, v_hinge, w_g), speed, aero_state)
    r, c, dr = wing.r, wing.chord, wing.width
    f_c, f_n, alpha = _strip_translational(aero, u_c, u_n, speed)
    half_rho_cdr = 0.5 * aero.rho * c * dr
    f_c, f_n = half_rho_cdr * f_c, half_rho_cdr * f_n
    x_cp = (wing.pitch_axis - aero.centre_of_pressure(acute_angle(alpha))) * c
    if aero.rotational:
        c_rot = jnp.pi * (0.75 - wing.pitch_axis)
        f_rot = c_rot * aero.rho * (-omega[1]) * speed * c**2 * dr
    else:
        f_rot = jnp.zeros_like(r)
    fn_cp = f_n + f_rot
    force = jnp.stack([jnp.sum(f_c), jnp.zeros_like(jnp.sum(f_c)), jnp.sum(fn_cp)])
    moment = jnp.stack([jnp.sum(r * fn_cp), -jnp.sum(x_cp * fn_cp), -jnp.sum(r * f_c)])
    if _damped(aero):
        f_rd, m_rd = rotational_damping(wing, aero, omega[1])
        force = force + jnp.stack([0.0, 0.0, jnp.sum(f_rd)])
        moment = moment + jnp.stack([jnp.sum(r * f_rd), jnp.sum(m_rd), 0.0])
    if aero.added_mass:
        f_am, x_h = added_mass_force(wing, aero, m, v_hinge, w_g)
        force = force + jnp.stack([0.0, 0.0, jnp.sum(f_am)])
        moment = moment + jnp.stack([jnp.sum(r * f_am), -jnp.sum(x_h * f_am), 0.0])
    return force, moment


def unsteady_states_rate(wing: Wing, aero: AeroModel, m: WingMotion, hinge_v_s, w_s, aero_state):
    """``ẋ`` (n, size) of the strips' Wagner states (:mod:`flapjax.aero.unsteady`)."""
    u_c, u_n, omega, _, _ = strip_flow(wing, aero, m, hinge_v_s, w_s)
    w34 = unsteady.three_quarter_downwash(wing, u_n, omega[1])
    return aero.unsteady.rates_of(safe_norm2(u_c, u_n), 0.5 * wing.chord, w34, aero_state)


def unsteady_equilibrium(wing: Wing, aero: AeroModel, m: WingMotion, hinge_v_s, w_s):
    """The strips' Wagner states of steady motion at this instant, ``x_k = A_k w₃/₄`` (n, size)."""
    _, u_n, omega, _, _ = strip_flow(wing, aero, m, hinge_v_s, w_s)
    return aero.unsteady.equilibrium(unsteady.three_quarter_downwash(wing, u_n, omega[1]))


def unsteady_forces(wing: Wing, aero: AeroModel, m: WingMotion, flow, speed, x):
    """The unsteady strip (:mod:`flapjax.aero.unsteady`): lagged circulatory force, Kramer's
    pitch-rate lift, apparent mass with Theodorsen's moment; ``x`` ``None`` = steady states."""
    u_c, u_n, omega, v_hinge, w_g = flow
    model = aero.unsteady
    r, c, dr = wing.r, wing.chord, wing.width
    w34 = unsteady.three_quarter_downwash(wing, u_n, omega[1])
    x = model.equilibrium(w34) if x is None else x
    delta = model.deficit(w34, x)
    if model.lift == "fitted":  # the fit at the lagged flow (U_c, U_n − δ), true speed
        f_c, f_n, alpha = _strip_translational(aero, u_c, u_n - delta, speed)
    else:  # the fit, plus the attached-flow normal force of δ (no leading-edge suction)
        f_c, f_n, alpha = _strip_translational(aero, u_c, u_n, speed)
        f_n = f_n + 2.0 * jnp.pi * delta * u_c
    half_rho_cdr = 0.5 * aero.rho * c * dr
    f_c, f_n = half_rho_cdr * f_c, half_rho_cdr * f_n
    x_cp = (wing.pitch_axis - aero.centre_of_pressure(acute_angle(alpha))) * c
    f_rot = jnp.pi * (0.75 - wing.pitch_axis) * aero.rho * (-omega[1]) * speed * c**2 * dr
    fn_cp = f_n + f_rot
    force = jnp.stack([jnp.sum(f_c), jnp.zeros_like(jnp.sum(f_c)), jnp.sum(fn_cp)])
    moment = jnp.stack([jnp.sum(r * fn_cp), -jnp.sum(x_cp * fn_cp), -jnp.sum(r * f_c)])
    if _damped(aero):
        f_rd, m_rd = rotational_damping(wing, aero, omega[1])
        force = force + jnp.stack([0.0, 0.0, jnp.sum(f_rd)])
        moment = moment + jnp.stack([jnp.sum(r * f_rd), jnp.sum(m_rd), 0.0])
    if model.apparent_mass:
        f_am, x_h = added_mass_force(wing, aero, m, v_hinge, w_g)
        # the turning of the apparent momentum m_a U_n z_g with the strip: −m_a U_n (ω × z_g)·x_g
        m_a = 0.25 * jnp.pi * aero.rho * c**2 * dr
        f_am_c = -m_a * (u_n - omega[1] * x_h) * omega[1]
        # the total pitch acceleration about the span, the body's rate held: d/dt(w_g + Ω_g)
        domega_y = jnp.cross(w_g, m.omega_g)[1] + m.domega_g[1]
        d_my = unsteady.pitch_moment_correction(wing, aero.rho, speed, omega[1], domega_y)
        force = force + jnp.stack([jnp.sum(f_am_c), 0.0, jnp.sum(f_am)])
        moment = moment + jnp.stack([jnp.sum(r * f_am), -jnp.sum(x_h * f_am) + jnp.sum(d_my),
                                     -jnp.sum(r * f_am_c)])
    return force, moment


def factorised_forces(wing: Wing, aero: AeroModel, m: WingMotion):
    """Exact span-factorised path for a body at rest; same result as :func:`strip_forces`."""
    omega = m.omega_g
    u_c, u_n = -omega[2], omega[0]  # U_i = r_i (u_c, u_n)
    speed = safe_norm2(u_c, u_n)
    # the barrier keeps XLA from recomputing the coefficient fit in every consumer
    f_c, f_n, alpha, speed = jax.lax.optimization_barrier(
        _strip_translational(aero, u_c, u_n, speed) + (speed,)
    )
    half_rho = 0.5 * aero.rho
    s = wing.moment
    d_cp = wing.pitch_axis - aero.centre_of_pressure(acute_angle(alpha))
    fx = half_rho * s(2, 1) * f_c
    fz = half_rho * s(2, 1) * f_n
    mx = half_rho * s(3, 1) * f_n
    my = -half_rho * d_cp * s(2, 2) * f_n
    mz = -half_rho * s(3, 1) * f_c
    if aero.rotational:
        psi = jnp.pi * (0.75 - wing.pitch_axis) * aero.rho * (-omega[1]) * speed
        fz = fz + s(1, 2) * psi
        mx = mx + s(2, 2) * psi
        my = my - d_cp * s(1, 3) * psi
    if _damped(aero):
        k2, k3 = damping_factors(wing.pitch_axis)
        q = damping_pressure(aero, omega[1])  # one Ω_y for every strip: the span sums factor
        fz = fz + q * k2 * s(0, 3)
        mx = mx + q * k2 * s(1, 3)
        my = my - q * k3 * s(0, 4)
    if aero.added_mass:
        # d/dt U_g = Ω̇ × p: normal component Ω̇_x r − Ω̇_y x_h
        k_c, k_r = -m.domega_g[1] * (wing.pitch_axis - 0.5), m.domega_g[0]
        g = -0.25 * jnp.pi * aero.rho
        fz = fz + g * (k_c * s(0, 3) + k_r * s(1, 2))
        mx = mx + g * (k_c * s(1, 3) + k_r * s(2, 2))
        my = my - g * (wing.pitch_axis - 0.5) * (k_c * s(0, 4) + k_r * s(1, 3))
    return jnp.stack([fx, jnp.zeros_like(fx), fz]), jnp.stack([mx, my, mz])


def segment_loads(wing: Wing, aero: AeroModel, m: WingMotion, hinge_v_s, w_s):
    """Strips with a frame each (articulated segments): ``(points_s, forces_s, couples_s)``, (3, n).

    Strip ``i``'s frame is ``R_sg[:, :, i]``, its reference point
    ``translation_s[:, i]`` relative to the hinge (S), moving at ``velocity_s``
    on the body; the strip's pitch-axis point is that point plus
    ``r_i y_g``.  Forces act at that point (translational and rotational at the
    centre of pressure, whose chordwise offset gives the couple); couples are
    about the point.  ``hinge_v_s`` and ``w_s`` as in :func:`strip_forces`.
    """
    if aero.added_mass:  # refused by Surface.check; here for a surface built without it
        raise ValueError("segment_loads: added_mass=True is not available for articulated "
                         "segments (translational and rotational forces only)")
    R = m.R_sg  # (3, 3, n)
    w_g = jnp.einsum("jin,j->in", R, w_s)
    omega = w_g + m.omega_g  # (3, n) total angular velocity of each strip, its own frame
    d = m.translation_s
    v_ref = hinge_v_s[:, None] + jnp.cross(w_s[:, None], d, axis=0) + m.velocity_s
    v_g = jnp.einsum("jin,jn->in", R, v_ref)
    r = wing.r
    c = wing.chord if m.chord_scale is None else wing.chord * m.chord_scale
    dr = wing.width if m.width_scale is None else wing.width * m.width_scale
    u_c = v_g[0] - r * omega[2]
    u_n = v_g[2] + r * omega[0]
    if aero.inflow is not None:
        v_i = aero.inflow.induced_velocity(wing, aero, R, omega, hinge_v_s)
        u_c, u_n = u_c + v_i * R[2, 0], u_n + v_i * R[2, 2]  # + v_i z_s, in each G
    speed = safe_norm2(u_c, u_n)
    f_c, f_n, alpha = _strip_translational(aero, u_c, u_n, speed, m.alpha0)
    half_rho_cdr = 0.5 * aero.rho * c * dr
    f_c, f_n = half_rho_cdr * f_c, half_rho_cdr * f_n
    x_cp = (wing.pitch_axis - aero.centre_of_pressure(acute_angle(alpha))) * c
    if aero.rotational:
        f_n = f_n + jnp.pi * (0.75 - wing.pitch_axis) * aero.rho * (-omega[1]) * speed * c**2 * dr
    couple_y = -x_cp * f_n
    if _damped(aero):
        k2, k3 = damping_factors(wing.pitch_axis)
        q = damping_pressure(aero, omega[1])
        f_n = f_n + q * k2 * c**3 * dr
        couple_y = couple_y - q * k3 * c**4 * dr
    forces = R[:, 0] * f_c[None] + R[:, 2] * f_n[None]
    return d + R[:, 1] * r[None], forces, R[:, 1] * couple_y[None]
