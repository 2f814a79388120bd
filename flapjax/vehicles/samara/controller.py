"""NDI altitude and INDI lateral control of the samara drone (after Bai et al. 2022).

Designed on revolution-averaged models of :mod:`flapjax.vehicles.samara.dynamics`,
it drives the full spinning model through its two propeller thrusts.  World
frame W (z up), SI units, ``I× = [[0, 1], [−1, 0]]``.

Altitude (nonlinear dynamic inversion).  ``z̃ = z − z_d`` is asked to obey
``z̃⁽³⁾ + λ₂z̃⁽²⁾ + λ₁z̃⁽¹⁾ + λ₀z̃ = 0``.  From ``m z̈ = C_T Ω² − b_z ż − m g``
(near upright; ``Ω = |Ω_z|``), ``z̃⁽²⁾ = (C_T/m)Ω² − (b_z/m)ż − g − z̈_d`` and
``z̃⁽³⁾ = (2C_T/m) Ω Ω̇ − (b_z/m) z̈ − z_d⁽³⁾``, solved for the virtual input
``Ω̇``; the spin equation ``I_z Ω̇ = r_m (t_p,1 + t_p,2) − C_Q Ω²`` then gives the
total thrust.

Lateral (incremental NDI).  The averaged horizontal propeller force ``f`` is
the virtual input of the averaged model (:func:`averaged_plant`)::

    m p̈ = −b ṗ + m g I× ξ + f
    I_d ξ̈ = −(I_z Ω_z I× + c) ξ̇ + (l_cp b I× − κ Ω_z) ṗ + (κ_p − h_p I×) f

(``κ_p f`` the propellers' reaction torque, ``−h_p I× f`` the average moment
of their thrusts ``h_p`` above the CoM).  The law is designed on its
gyroscopic limit (:func:`design_plant`, ``I_d ξ̈`` dropped)::

    (c + I_z Ω_z I×) ξ̇ = (l_cp b I× − κ Ω_z) ṗ + (κ_p − h_p I×) f,

state ``x = (ξ, ṗ, p)``, ``ẋ = A x + B f``.  The dropped nutation (≈ 48 rad/s
in the axisymmetric average) is not what a two-blade rotor does: its in-plane
inertias differ by a factor ≈ 50
(:func:`flapjax.vehicles.samara.spinning_inertia`) and its fast attitude
modes are two real decays in the spinning frame (≈ −7 and −430 /s,
:func:`flapjax.vehicles.samara.full_linearisation`).  Both share the slow
precession, which the gyroscopic model keeps; so the lateral loop is kept slow
against the spin (≈ 25 rad/s) and those decays.

The controlled output is the horizontal position of the point a height ``h``
up the spin axis, ``y = p + h n_xy = p + h I× ξ = C x``.  With the error
``ỹ = y − p_d`` the law imposes ``ỹ⁽⁴⁾ + λ₃ỹ⁽³⁾ + λ₂ỹ⁽²⁾ + λ₁ỹ⁽¹⁾ + λ₀ỹ = 0``,
where ``y⁽ʲ⁾ = CAʲx + Σ_{i<j} CA^{j−1−i}B f⁽ⁱ⁾``.  The force derivatives are
increments of the held commands, ``ḟ ≈ (f_k − f_{k−1})/Δt``,
``f̈ ≈ (f_k − 2f_{k−1} + f_{k−2})/Δt²``,
``f⃛ ≈ (f_k − 3f_{k−1} + 3f_{k−2} − f_{k−3})/Δt³``, and the force at the
sampling instant is the mean ``(f_k + f_{k−1})/2`` of the command being left
and the one being set (a zero-order hold lags by ``Δt/2``), all with the one
control period ``Δt``; the result is affine in ``f_k`` and solved (2 × 2).
In steady hover ``ξ = 0``, so ``p → p_d``.

Why ``h``.  For ``h = 0`` (the published law: the position itself, ``CB = 0``,
``p⁽⁴⁾`` containing ``f, ḟ, f̈``) the inversion leaves the attitude motion
that holds ``p`` fixed as internal dynamics.  Holding ``p`` needs
``f = −mg I× ξ``, whose moment ``(κ_p − h_p I×) f`` precesses the spin axis
away from upright: for the preset the zeros of ``f → p`` lie at
``+0.04 ± 0.30i /s`` (``+0.13 ± 0.04i`` without the lever arm;
:func:`transmission_zeros`), so the commanded force and the tilt grow without
bound while ``p`` tracks, whatever the ``λ``'s.  Moving the output point up
the spin axis moves those zeros into the left half-plane (on the design
model ``−0.87 ± 0.51i`` and ``−8.4 ± 4.9i`` /s at ``h = 1 m``, ``−0.88 ± 0.11i``
and ``−9.2 ± 1.1i`` at the default ``h = 1.2 m``);
``CB ≠ 0`` then adds the ``f⃛`` term.  The right-half-plane zeros of
``f → p`` remain a property of the vehicle: a quick step in ``p`` needs a
transverse excursion.

Only the differential thrust is free: ``t_p,1 − t_p,2 = 2 x̂ᵀ f`` with ``x̂``
propeller 1's thrust axis projected on the horizontal and advanced by
``Ω_z Δt/2`` (the axis turns by ``Ω_z Δt`` while the thrusts are held; the
mean direction over the hold is the mid-period one; without this lead the
applied mean force is turned by 3.6° at 5 ms, which halves the decay rate of
the default loop on the full model, slowest Floquet exponent −0.19 instead of
−0.39 /s); over one revolution ``2 x̂ x̂ᵀ f`` averages to ``f``.  The
differential thrust is limited to ``|t_p,1 − t_p,2| ≤ t_p,1 + t_p,2`` (no
propeller pushes backwards); each step records whether the limit acted
(``saturated``).  The inclination ``ξ`` is read from the spin axis ``n = R ẑ``
(``n_xy = I× ξ``).  :func:`floquet_exponents` checks the loop on the full
spinning model: the exact linearisation of the sampled closed loop over one
revolution.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import scipy.linalg

from flapjax.control.base import AbstractController, evaluate
from flapjax.frames import quat_to_rotmat
from flapjax.vehicles.samara.dynamics import FlightParameters
from flapjax.vehicles.samara.reduced import I_CROSS

ALTITUDE_POLE = 3.0  # rad/s
LATERAL_POLE = 1.2  # rad/s
OUTPUT_HEIGHT = 1.2  # m, controlled point up the spin axis
CONTROL_DT = 0.005  # s
ORDER = 4  # of the lateral error dynamics


def _poly(pole, n):
    """Coefficients ``(λ₀, …, λ_{n−1})`` of ``(s + pole)ⁿ``, lowest first."""
    return np.poly(np.full(n, -float(pole)))[::-1][:n]


class NDIGains(eqx.Module):
    """Error-dynamics coefficients (lowest power first), output height ``h`` (m), period (s).

    Defaults: altitude poles all at −3 rad/s (``(s + 3)³``), lateral poles all
    at −1.2 rad/s (``(s + 1.2)⁴``), ``h = 1.2 m``, control period 5 ms.
    """

    altitude: jnp.ndarray = eqx.field(
        default_factory=lambda: jnp.asarray(_poly(ALTITUDE_POLE, 3)))
    lateral: jnp.ndarray = eqx.field(
        default_factory=lambda: jnp.asarray(_poly(LATERAL_POLE, ORDER)))
    output_height: jnp.ndarray = eqx.field(default_factory=lambda: jnp.asarray(OUTPUT_HEIGHT))
    dt: float = eqx.field(static=True, default=CONTROL_DT)

    @staticmethod
    def from_poles(altitude_pole=ALTITUDE_POLE, lateral_pole=LATERAL_POLE,
                   output_height=OUTPUT_HEIGHT, dt=CONTROL_DT) -> NDIGains:
        """Gains placing every error pole at ``−altitude_pole`` / ``−lateral_pole`` (rad/s)."""
        for name, value in (("altitude_pole", altitude_pole), ("lateral_pole", lateral_pole),
                            ("dt", dt)):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"NDIGains: {name} must be positive, got {value!r}")
        if not np.isfinite(output_height):
            raise ValueError(f"NDIGains: output_height must be finite, got {output_height!r}")
        return NDIGains(jnp.asarray(_poly(altitude_pole, 3)),
                        jnp.asarray(_poly(lateral_pole, ORDER)),
                        jnp.asarray(float(output_height)), float(dt))

    def to_dict(self):
        """SI description: polynomial coefficients, ``output_height_m``, ``dt_s``."""
        return {"altitude": np.asarray(self.altitude).tolist(),
                "lateral": np.asarray(self.lateral).tolist(),
                "output_height_m": float(self.output_height), "dt_s": self.dt}


def inclination(r_wc, w_c):
    """``(ξ, ξ̇, Ω_z)`` from the attitude ``R_wc`` and the body rate (rad, rad/s)."""
    ix = jnp.asarray(I_CROSS)
    n = r_wc[:, 2]
    xi = -ix @ n[:2]  # I×⁻¹ = −I×
    w_w = r_wc @ w_c
    omega_z = w_c[2]
    return xi, w_w[:2] - omega_z * (ix @ xi), omega_z


def altitude_thrust(prm: FlightParameters, lam, z, dz, spin, z_d):
    """Total thrust ``t_p,1 + t_p,2`` (N) from the altitude NDI law (``spin = |Ω_z|``)."""
    m = prm.mass
    zdd = prm.C_T * spin**2 / m - prm.b_z * dz / m - prm.gravity
    nu = -lam[2] * zdd - lam[1] * dz - lam[0] * (z - z_d)
    spin_rate_cmd = (nu + prm.b_z / m * zdd) * m / (2.0 * prm.C_T * spin)
    return (prm.J[2] * spin_rate_cmd + prm.C_Q * spin**2) / prm.r_m


def _spin(prm, omega_z):
    return prm.hover_spin if omega_z is None else omega_z


def _moments(prm, om, dp, f):
    """Averaged aerodynamic and propeller moments on the attitude (N·m), world x–y."""
    ix = jnp.asarray(I_CROSS)
    return (prm.l_cp * prm.b * (ix @ dp) - prm.kappa * om * dp
            + prm.kappa_p * f - prm.h_p * (ix @ f))


def averaged_plant(prm: FlightParameters, x, f, omega_z=None):
    """Averaged model ``ẋ`` for ``x = (ξ, ξ̇, ṗ, p)`` (8,) and force ``f`` (2,) N.

    ``omega_z``: signed spin rate (rad/s), default the hover spin; ``I_d`` the
    mean of the two in-plane inertias.
    """
    ix = jnp.asarray(I_CROSS)
    xi, dxi, dp = x[0:2], x[2:4], x[4:6]
    om = _spin(prm, omega_z)
    i_d = 0.5 * (prm.J[0] + prm.J[1])
    ddxi = (-(prm.J[2] * om) * (ix @ dxi) - prm.c * dxi + _moments(prm, om, dp, f)) / i_d
    ddp = (-prm.b * dp + prm.mass * prm.gravity * (ix @ xi) + f) / prm.mass
    return jnp.concatenate([dxi, ddxi, ddp, dp])


def design_plant(prm: FlightParameters, x, f, omega_z=None):
    """Gyroscopic design model ``ẋ`` for ``x = (ξ, ṗ, p)`` (6,) and ``f`` (2,) N."""
    ix = jnp.asarray(I_CROSS)
    xi, dp = x[0:2], x[2:4]
    om = _spin(prm, omega_z)
    gyro = prm.c * jnp.eye(2) + (prm.J[2] * om) * ix
    dxi = jnp.linalg.solve(gyro, _moments(prm, om, dp, f))
    ddp = (-prm.b * dp + prm.mass * prm.gravity * (ix @ xi) + f) / prm.mass
    return jnp.concatenate([dxi, ddp, dp])


@jax.jit
def _averaged_matrices(prm):
    x0 = jnp.zeros(8)
    a = jax.jacfwd(lambda x: averaged_plant(prm, x, jnp.zeros(2)))(x0)
    b = jax.jacfwd(lambda f: averaged_plant(prm, x0, f))(jnp.zeros(2))
    return a, b


def design_matrices(prm: FlightParameters, omega_z=None):
    """``(A (6, 6), B (6, 2))`` of :func:`design_plant`, by ``jax.jacfwd``."""
    x0, f0 = jnp.zeros(6), jnp.zeros(2)
    a = jax.jacfwd(lambda x: design_plant(prm, x, f0, omega_z))(x0)
    b = jax.jacfwd(lambda f: design_plant(prm, x0, f, omega_z))(f0)
    return a, b


def output_matrix(h):
    """``C`` (2, 6) on ``(ξ, ṗ, p)``: ``y = p + h I× ξ``, the point ``h`` (m) up the spin axis."""
    return jnp.concatenate([h * jnp.asarray(I_CROSS), jnp.zeros((2, 2)), jnp.eye(2)], axis=1)


def transmission_zeros(prm: FlightParameters, output_height=0.0, *, model="averaged"):
    """Zeros (1/s) of ``f → p + h I× ξ`` at hover: the internal dynamics an exact inversion leaves.

    ``model``: ``"averaged"`` (:func:`averaged_plant`) or ``"design"``
    (:func:`design_plant`).  Finite generalised eigenvalues of the Rosenbrock
    pencil ``[[A − sI, B], [C, 0]]``.
    """
    if model == "averaged":
        n = 8
        a, b = _averaged_matrices(prm)
        z = np.zeros((2, 2))
        c = np.concatenate([output_height * I_CROSS, z, z, np.eye(2)], axis=1)
    elif model == "design":
        n = 6
        a, b = jax.jit(design_matrices)(prm)
        c = np.asarray(output_matrix(output_height))
    else:
        raise ValueError(f"transmission_zeros: model must be 'averaged' or 'design', got {model!r}")
    top = np.concatenate([np.asarray(a), np.asarray(b)], axis=1)
    pencil_a = np.concatenate([top, np.concatenate([c, np.zeros((2, 2))], axis=1)])
    pencil_b = np.zeros((n + 2, n + 2))
    pencil_b[:n, :n] = np.eye(n)
    w = scipy.linalg.eigvals(pencil_a, pencil_b)
    w = w[np.isfinite(w) & (np.abs(w) < 1e6)]
    return w[np.argsort(-w.real)]


class ControllerMemory(eqx.Module):
    """The last three force commands ``f_{k−1}, f_{k−2}, f_{k−3}`` (2,) N."""

    f1: jnp.ndarray
    f2: jnp.ndarray
    f3: jnp.ndarray

    @staticmethod
    def zeros():
        z = jnp.zeros(2)
        return ControllerMemory(z, z, z)

    def push(self, f):
        return ControllerMemory(f, self.f1, self.f2)


def lateral_force(prm: FlightParameters, gains: NDIGains, x, omega_z, memory: ControllerMemory,
                  p_d):
    """INDI horizontal force ``f_k`` (2,) N from ``x = (ξ, ṗ, p)`` and the past commands."""
    a, b = design_matrices(prm, omega_z)
    c = output_matrix(gains.output_height)
    lam, dt = gains.lateral, gains.dt
    f1, f2, f3 = memory.f1, memory.f2, memory.f3
    ca = [c]
    for _ in range(ORDER):
        ca.append(ca[-1] @ a)
    cab = [m @ b for m in ca]  # C Aʲ B

    def residual(f):
        d = (0.5 * (f + f1), (f - f1) / dt, (f - 2.0 * f1 + f2) / dt**2,
             (f - 3.0 * f1 + 3.0 * f2 - f3) / dt**3)
        ys = [ca[0] @ x - p_d]
        for j in range(1, ORDER + 1):
            ys.append(ca[j] @ x + sum(cab[j - 1 - i] @ d[i] for i in range(j)))
        return ys[ORDER] + sum(lam[j] * ys[j] for j in range(ORDER))

    r0 = residual(jnp.zeros(2))
    jac = jax.jacfwd(residual)(jnp.zeros(2))
    return -jnp.linalg.solve(jac, r0)


def control(prm: FlightParameters, gains: NDIGains, y, reference, memory: ControllerMemory):
    """``(thrusts (2,), memory, f (2,), saturated)`` for state ``y`` and ``reference = (x, y, z)_d``."""
    r = quat_to_rotmat(y[6:10])
    xi, _, omega_z = inclination(r, y[10:13])
    total = altitude_thrust(prm, gains.altitude, y[2], y[5], jnp.abs(omega_z), reference[2])
    x = jnp.concatenate([xi, y[3:5], y[0:2]])
    f = lateral_force(prm, gains, x, omega_z, memory, reference[:2])
    axis = r[:2, 0] / jnp.linalg.norm(r[:2, 0])
    lead = 0.5 * omega_z * gains.dt  # the mean thrust direction over the hold
    cl, sl = jnp.cos(lead), jnp.sin(lead)
    axis = jnp.stack([cl * axis[0] - sl * axis[1], sl * axis[0] + cl * axis[1]])
    limit = jnp.maximum(total, 0.0)
    diff_cmd = 2.0 * axis @ f
    diff = jnp.clip(diff_cmd, -limit, limit)
    thrusts = jnp.stack([0.5 * (limit + diff), 0.5 * (limit - diff)])
    saturated = (jnp.abs(diff_cmd) > limit) | (total < 0.0)
    return thrusts, memory.push(f), f, saturated


class NDIController(AbstractController):
    """The NDI altitude / INDI lateral law (:func:`control`) as a controller of :func:`flapjax.fly`.

    ``reference``: the desired position ``(x, y, z)_d`` (m, world), an array or
    ``reference(t)``; memory: the last three force commands; info: the virtual
    input ``force`` (2,) N and ``saturated``.  Controls: the two tip thrusts (N).
    """

    prm: FlightParameters
    gains: NDIGains

    def init(self, t0, y0, reference):
        return ControllerMemory.zeros()

    def __call__(self, t, y, reference, memory):
        thrusts, memory, f, sat = control(self.prm, self.gains, y, evaluate(reference, t), memory)
        return thrusts, memory, {"force": f, "saturated": sat}
