"""NDI altitude and INDI lateral control of the samara drone (after Bai et al. 2022).

Designed on the revolution-averaged reduced model of
:mod:`flapjax.vehicles.samara_dynamics`, it drives the full spinning model
through its two propeller thrusts.  World frame W (z up), SI units.

Altitude (nonlinear dynamic inversion).  ``z̃ = z − z_d`` is asked to obey
``z̃''' + λ₂z̃'' + λ₁z̃' + λ₀z̃ = 0``.  From ``m z̈ = C_T Ω² − b_z ż − m g``
(near upright; ``Ω = |Ω_z|``), ``z̃'' = (C_T/m)Ω² − (b_z/m)ż − g − z̈_d`` and
``z̃''' = (2C_T/m) Ω Ω̇ − (b_z/m) z̈ − z_d'''``, solved for the virtual input
``Ω̇``; the spin equation ``I_z Ω̇ = r_m (t_p,1 + t_p,2) − C_Q Ω²`` then gives the
total thrust.

Lateral (incremental NDI).  With the averaged horizontal propeller force
``f`` as virtual input the averaged design model ``ẋ = A x + B f``,
``x = (ξ, ξ̇, ṗ, p)``, reads (:func:`averaged_plant`)::

    m p̈ = −b ṗ + m g I× ξ + f
    I_d ξ̈ = −(I_z Ω_z I× + c) ξ̇ + (l_cp b I× − κ Ω_z) ṗ + (κ_p − h_p I×) f

(``κ_p f`` the propellers' reaction torque, ``−h_p I× f`` the average moment
of their thrusts ``h_p`` above the CoM).  The controlled output is the
horizontal position of a point a height ``h`` up the spin axis,
``y = p + h n_xy = p + h I× ξ = C x``.  Its fourth derivative contains ``f``,
``ḟ`` and ``f̈``: ``y'''' = CA⁴x + CA³B f + CA²B ḟ + CAB f̈``.  The increments
``ḟ ≈ (f_k − f_{k−1})/Δt`` and ``f̈ ≈ (f_k − 2f_{k−1} + f_{k−2})/Δt²`` (``Δt``
the control period, the same ``Δt`` at which ``f`` is updated and held) make
``ỹ'''' + λ₃ỹ''' + λ₂ỹ'' + λ₁ỹ' + λ₀ỹ = 0`` (``ỹ = y − p_d``) affine in
``f_k``, which is solved (2 × 2).  In steady hover ``ξ = 0``, so ``p → p_d``.

Why ``h``.  With ``h = 0`` (the position itself) the inversion leaves four
internal (zero) dynamics — the attitude motion that keeps ``p`` fixed — and
for the preset they are unstable: holding ``p`` needs ``f = −mg I× ξ``, whose
moment ``(κ_p − h_p I×) f`` makes the spin axis precess away from upright
(:func:`closed_loop_eigenvalues` shows real parts +0.04 /s with the propellers'
lever arm, +0.13 /s without).  The commanded force then grows without bound
while ``p`` tracks.  Moving the output point up the spin axis places these
zeros in the left half-plane (≈ −1.1 ± 0.2i and −5.3 /s at ``h = 1.1 m``).

Only the differential thrust is free, so ``t_p,1 − t_p,2 = 2 x̂_hᵀ f`` with
``x̂_h`` propeller 1's thrust axis projected on the horizontal; over one
revolution the product averages to ``f``.  The differential thrust is limited
to ``|t_p,1 − t_p,2| ≤ t_p,1 + t_p,2`` (neither propeller pushes backwards);
each step records whether the limit acted (``saturated``).  The inclination
``ξ`` and its rate are read from the spin axis ``n = R ẑ`` (``n_xy = I× ξ``)
and the world angular velocity (``ω_xy = ξ̇ + Ω_z I× ξ``).  The lateral poles
(default all at −0.8 rad/s) sit far below the spin rate (≈ 25 rad/s) and the
averaged model's nutation (≈ 48 rad/s), where the averaged model holds.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import scipy.linalg

from flapjax.frames import quat_to_rotmat
from flapjax.vehicles.samara_dynamics import I_CROSS, FlightParameters, hover_state, vector_field

ALTITUDE_POLE = 3.0  # rad/s
LATERAL_POLE = 0.8  # rad/s
OUTPUT_HEIGHT = 1.1  # m, controlled point up the spin axis
CONTROL_DT = 0.005  # s


def _poly(pole, n):
    """Coefficients ``(λ₀, …, λ_{n−1})`` of ``(s + pole)ⁿ``, lowest first."""
    return np.poly(np.full(n, -float(pole)))[::-1][:n]


class NDIGains(eqx.Module):
    """Error-dynamics coefficients (lowest power first), output height ``h`` (m), period (s).

    Defaults: altitude poles all at −3 rad/s (``(s + 3)³``), lateral poles all
    at −0.8 rad/s (``(s + 0.8)⁴``), ``h = 1.1 m``, control period 5 ms.
    """

    altitude: jnp.ndarray = eqx.field(
        default_factory=lambda: jnp.asarray(_poly(ALTITUDE_POLE, 3)))
    lateral: jnp.ndarray = eqx.field(default_factory=lambda: jnp.asarray(_poly(LATERAL_POLE, 4)))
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
        return NDIGains(jnp.asarray(_poly(altitude_pole, 3)), jnp.asarray(_poly(lateral_pole, 4)),
                        jnp.asarray(float(output_height)), float(dt))

    def to_dict(self):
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


def averaged_plant(prm: FlightParameters, x, f, omega_z=None):
    """Averaged design model ``ẋ`` for ``x = (ξ, ξ̇, ṗ, p)`` (8,) and force ``f`` (2,) N.

    ``omega_z``: signed spin rate (rad/s), default the hover spin; ``I_d`` the
    mean of the two in-plane inertias.
    """
    ix = jnp.asarray(I_CROSS)
    xi, dxi, dp = x[0:2], x[2:4], x[4:6]
    om = prm.hover_spin if omega_z is None else omega_z
    i_d = 0.5 * (prm.J[0] + prm.J[1])
    ddxi = (-(prm.J[2] * om) * (ix @ dxi) - prm.c * dxi + prm.l_cp * prm.b * (ix @ dp)
            - prm.kappa * om * dp + prm.kappa_p * f - prm.h_p * (ix @ f)) / i_d
    ddp = (-prm.b * dp + prm.mass * prm.gravity * (ix @ xi) + f) / prm.mass
    return jnp.concatenate([dxi, ddxi, ddp, dp])


def design_matrices(prm: FlightParameters, omega_z=None):
    """``(A (8, 8), B (8, 2))`` of :func:`averaged_plant`, by ``jax.jacfwd``."""
    x0, f0 = jnp.zeros(8), jnp.zeros(2)
    a = jax.jacfwd(lambda x: averaged_plant(prm, x, f0, omega_z))(x0)
    b = jax.jacfwd(lambda f: averaged_plant(prm, x0, f, omega_z))(f0)
    return a, b


def output_matrix(h):
    """``C`` (2, 8): ``y = p + h I× ξ``, the horizontal position of the point ``h`` up the axis."""
    z = jnp.zeros((2, 2))
    return jnp.concatenate([h * jnp.asarray(I_CROSS), z, z, jnp.eye(2)], axis=1)


def lateral_force(prm: FlightParameters, gains: NDIGains, x, omega_z, f1, f2, p_d):
    """INDI horizontal force ``f_k`` (2,) N from the averaged state ``x`` and ``f_{k−1}, f_{k−2}``."""
    a, b = design_matrices(prm, omega_z)
    c = output_matrix(gains.output_height)
    lam, dt = gains.lateral, gains.dt
    ca = [c]
    for _ in range(4):
        ca.append(ca[-1] @ a)
    g0, g1, g2 = ca[1] @ b, ca[2] @ b, ca[3] @ b

    def residual(f):
        df = (f - f1) / dt
        ddf = (f - 2.0 * f1 + f2) / dt**2
        y0 = ca[0] @ x - p_d
        y1 = ca[1] @ x
        fm = 0.5 * (f + f1)
        y2 = ca[2] @ x + g0 @ fm
        y3 = ca[3] @ x + g1 @ fm + g0 @ df
        y4 = ca[4] @ x + g2 @ fm + g1 @ df + g0 @ ddf
        return y4 + lam[3] * y3 + lam[2] * y2 + lam[1] * y1 + lam[0] * y0

    r0 = residual(jnp.zeros(2))
    jac = jax.jacfwd(residual)(jnp.zeros(2))
    return -jnp.linalg.solve(jac, r0)


def closed_loop_eigenvalues(prm: FlightParameters, gains: NDIGains | None = None):
    """Continuous-equivalent eigenvalues ``log(z)/Δt`` (12,) of the sampled averaged loop.

    The averaged model under the lateral law with zero-order hold on ``f``
    (exact discretisation), state ``(x, f_{k−1}, f_{k−2})``: eight eigenvalues
    near the designed poles, four at the internal dynamics of the output ``y``.
    """
    gains = NDIGains() if gains is None else gains
    a, b = (np.asarray(m) for m in design_matrices(prm))
    dt = gains.dt
    big = np.zeros((10, 10))
    big[:8, :8], big[:8, 8:] = a, b
    e = scipy.linalg.expm(big * dt)
    phi, gam = e[:8, :8], e[:8, 8:]

    def law(z):
        return lateral_force(prm, gains, z[:8], prm.hover_spin, z[8:10], z[10:12], jnp.zeros(2))

    k = np.asarray(jax.jacfwd(law)(jnp.zeros(12)))  # f_k = k @ (x, f1, f2)
    m = np.zeros((12, 12))
    m[:8] = np.concatenate([phi, np.zeros((8, 4))], axis=1) + gam @ k
    m[8:10] = k
    m[10:12, 8:10] = np.eye(2)
    return np.log(np.linalg.eigvals(m).astype(complex)) / dt


class ControllerMemory(eqx.Module):
    f1: jnp.ndarray  # f_{k-1} (2,) N
    f2: jnp.ndarray  # f_{k-2}


def control(prm: FlightParameters, gains: NDIGains, y, reference, memory: ControllerMemory):
    """``(thrusts (2,), memory, f (2,), saturated)`` for state ``y`` and ``reference = (x, y, z)_d``."""
    r = quat_to_rotmat(y[6:10])
    xi, dxi, omega_z = inclination(r, y[10:13])
    total = altitude_thrust(prm, gains.altitude, y[2], y[5], jnp.abs(omega_z), reference[2])
    x = jnp.concatenate([xi, dxi, y[3:5], y[0:2]])
    f = lateral_force(prm, gains, x, omega_z, memory.f1, memory.f2, reference[:2])
    axis = r[:2, 0]
    axis = axis / jnp.linalg.norm(axis)
    limit = jnp.maximum(total, 0.0)
    diff_cmd = 2.0 * axis @ f
    diff = jnp.clip(diff_cmd, -limit, limit)
    thrusts = jnp.stack([0.5 * (limit + diff), 0.5 * (limit - diff)])
    saturated = (jnp.abs(diff_cmd) > limit) | (total < 0.0)
    return thrusts, ControllerMemory(f, memory.f1), f, saturated


def _step(prm, y, thrusts, dt, substeps=2):
    """Classical RK4 over one control period (``substeps`` steps), thrusts held."""
    h = dt / substeps

    def rk4(y, _):
        f = lambda z: vector_field(0.0, z, (prm, thrusts))
        k1 = f(y)
        k2 = f(y + 0.5 * h * k1)
        k3 = f(y + 0.5 * h * k2)
        k4 = f(y + h * k3)
        return y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4), None

    y1, _ = jax.lax.scan(rk4, y, None, length=substeps)
    return y1.at[6:10].set(y1[6:10] / jnp.linalg.norm(y1[6:10]))


@eqx.filter_jit
def _closed_loop(prm, gains, y0, mem0, refs):
    def body(carry, ref):
        y, mem = carry
        thrusts, mem, f, sat = control(prm, gains, y, ref, mem)
        return (_step(prm, y, thrusts, gains.dt), mem), (y, thrusts, f, sat)

    (y_end, mem_end), out = jax.lax.scan(body, (y0, mem0), refs)
    return y_end, mem_end, out


def _check_run(altitude, t_step, t_final, step):
    for name, value in (("altitude", altitude), ("t_step", t_step), ("t_final", t_final)):
        if not np.isfinite(value) or value < 0:
            raise ValueError(f"lateral_step: {name} must be ≥ 0 and finite, got {value!r}")
    step = np.asarray(step, dtype=float)
    if step.shape != (2,) or not np.all(np.isfinite(step)):
        raise ValueError(f"lateral_step: step must be two finite numbers (m), got {step!r}")
    return step


def lateral_step(prm: FlightParameters, gains: NDIGains | None = None, *, altitude=1.0,
                 step=(0.2, 0.0), t_step=1.0, t_final=10.0, chunk_s=None, progress=None):
    """Full spinning model from hover at ``altitude`` (m), lateral reference step at ``t_step``.

    Integrates in jitted chunks of ``chunk_s`` seconds (default: one chunk),
    calling ``progress(t_done, t_final)`` after each.  Returns a dict of NumPy
    arrays: ``t`` (s), ``y`` (n, 13) states, ``thrusts`` (n, 2) N, ``force``
    (n, 2) the virtual input, ``saturated`` (n,) bool, ``reference`` (n, 3) m.
    """
    gains = NDIGains() if gains is None else gains
    step = _check_run(altitude, t_step, t_final, step)
    n = int(round(t_final / gains.dt))
    t = np.arange(n) * gains.dt
    refs = np.zeros((n, 3))
    refs[:, 2] = altitude
    refs[t >= t_step, 0:2] = step
    y, _ = hover_state(prm, (0.0, 0.0, altitude))
    mem = ControllerMemory(jnp.zeros(2), jnp.zeros(2))
    per = n if chunk_s is None else max(1, int(round(chunk_s / gains.dt)))
    parts = []
    for k in range(0, n, per):
        block = refs[k:k + per]
        if block.shape[0] < per:  # pad the last chunk: one compiled shape
            block = np.concatenate([block, np.repeat(block[-1:], per - block.shape[0], 0)])
        y, mem, out = _closed_loop(prm, gains, y, mem, jnp.asarray(block))
        parts.append([np.asarray(o) for o in out])
        if progress is not None:
            progress(min((k + per) * gains.dt, t_final), t_final)
    ys, thrusts, force, sat = (np.concatenate(p)[:n] for p in zip(*parts, strict=True))
    return {"t": t, "y": ys, "thrusts": thrusts, "force": force, "saturated": sat,
            "reference": refs, "t_step": float(t_step), "gains": gains.to_dict()}


@eqx.filter_jit
def _reduced_loop(prm, gains, refs):
    dt = gains.dt

    def body(carry, p_d):
        x, f1, f2 = carry
        f = lateral_force(prm, gains, x, prm.hover_spin, f1, f2, p_d)
        k1 = averaged_plant(prm, x, f)
        k2 = averaged_plant(prm, x + 0.5 * dt * k1, f)
        k3 = averaged_plant(prm, x + 0.5 * dt * k2, f)
        k4 = averaged_plant(prm, x + dt * k3, f)
        return (x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4), f, f1), (x, f)

    _, out = jax.lax.scan(body, (jnp.zeros(8), jnp.zeros(2), jnp.zeros(2)), refs)
    return out


def reduced_lateral_step(prm: FlightParameters, gains: NDIGains | None = None, *,
                         step=(0.2, 0.0), t_step=1.0, t_final=10.0):
    """The INDI lateral loop on the averaged design model (RK4, zero-order hold on ``f``).

    Same result layout as :func:`lateral_step` (``y`` columns 0–1: position,
    3–4: velocity; thrusts are the peaks of the modulated pair) plus ``xi``.
    """
    gains = NDIGains() if gains is None else gains
    step = _check_run(0.0, t_step, t_final, step)
    n = int(round(t_final / gains.dt))
    t = np.arange(n) * gains.dt
    refs = np.zeros((n, 3))
    refs[t >= t_step, 0:2] = step
    xs, f = _reduced_loop(prm, gains, jnp.asarray(refs[:, :2]))
    xs, f = np.asarray(xs), np.asarray(f)
    y = np.zeros((n, 13))
    y[:, 0:2], y[:, 3:5] = xs[:, 6:8], xs[:, 4:6]
    y[:, 6] = 1.0
    t_hover = float(prm.hover_thrust)
    diff = 2.0 * np.linalg.norm(f, axis=1)  # peak of the modulated difference
    return {"t": t, "y": y, "thrusts": np.stack([t_hover + 0.5 * diff, t_hover - 0.5 * diff], 1),
            "force": f, "saturated": diff > 2.0 * t_hover, "reference": refs,
            "t_step": float(t_step), "xi": xs[:, 0:2], "gains": gains.to_dict()}


def tilt(run):
    """Inclination of the spin axis from vertical (rad) along a run."""
    if "xi" in run:
        return np.linalg.norm(run["xi"], axis=1)
    q = run["y"][:, 6:10]
    return np.arccos(np.clip(1.0 - 2.0 * (q[:, 1] ** 2 + q[:, 2] ** 2), -1.0, 1.0))


def step_metrics(run, band=0.02):
    """Settling time (s after the step, into ``band`` × step size, staying), peaks, limits.

    ``settled`` needs finite states and the last sample inside the band.
    """
    t, y, ref = run["t"], run["y"], run["reference"]
    after = t >= run["t_step"]
    size = np.linalg.norm(ref[-1, :2] - ref[0, :2])
    if not size > 0:
        raise ValueError("step_metrics: the run has no lateral step")
    err = np.linalg.norm(y[:, :2] - ref[:, :2], axis=1)
    finite = bool(np.all(np.isfinite(y)))
    outside = np.flatnonzero(after & ~(err <= band * size))
    settled = finite and (outside.size == 0 or outside[-1] < len(t) - 1)
    if not settled:
        t_settle = float("nan")
    else:
        t_settle = (t[outside[-1] + 1] - run["t_step"]) if outside.size else 0.0
    direction = (ref[-1, :2] - ref[0, :2]) / size
    overshoot = np.max((y[after, :2] - ref[0, :2]) @ direction) - size
    force = np.linalg.norm(run["force"], axis=1)
    return {
        "settled": settled,
        "settling_time_s": float(t_settle),
        "overshoot_m": float(max(overshoot, 0.0)),
        "peak_lateral_error_m": float(np.max(err[after])),
        "peak_altitude_error_m": float(np.max(np.abs(y[:, 2] - ref[:, 2]))),
        "final_lateral_error_m": float(err[-1]),
        "max_force_N": float(np.max(force)),
        "final_force_N": float(force[-1]),
        "min_thrust_N": float(np.min(run["thrusts"])),
        "max_thrust_N": float(np.max(run["thrusts"])),
        "saturated_fraction": float(np.mean(run["saturated"])),
        "max_tilt_deg": float(np.degrees(np.max(tilt(run)))),
        "final_tilt_deg": float(np.degrees(tilt(run)[-1])),
    }
