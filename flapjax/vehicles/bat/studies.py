"""The bat's studies: the effect of camber, and Monte Carlo uncertainty of the cycle averages.

Both evaluate the cycle-averaged aerodynamic wrench in level forward flight at
the vehicle's reference speed (``velocity_b = (V, 0, 0)``, body axes = world
axes): lift is ``F_z``, thrust ``F_x`` (N).

:func:`camber_study`
    the averages with the wing's camber as given (``camber_scale`` 1) and with
    a flat membrane (``camber_scale`` 0, α₀ ≡ 0), nothing else changed.
:func:`monte_carlo`
    ``n`` samples, evaluated together by ``jax.vmap`` of one jitted function:

    * marker noise (default 0.05 cm, standard deviation): the wing's series is
      sampled on ``phases`` phases, every sample perturbed and the series
      refitted (linear least squares, traced).  Positions get the marker noise
      ``σ``; chord and width ``σ√2`` (two markers); angles and the zero-lift
      angle ``σ√2 / c`` (two markers a chord ``c`` apart);
    * flight speed: ``V + σ_V ξ`` (default ``σ_V`` = 0.2 m/s);
    * the coefficients A, B, C each times ``1 + σ_c ξ`` (default 2 %),

    ``ξ`` independent standard normal.  ``scale`` multiplies every input
    uncertainty (0: no uncertainty, every sample the nominal average).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax.aero.wrench import wrench_history
from flapjax.analysis.averaging import averaged_wrench
from flapjax.kinematics.segments import evaluate_series, fit_series_jax, n_harmonics
from flapjax.vehicles.bat.preset import flight_velocity

WRENCH_NAMES = ("Fx_N", "Fy_N", "Fz_N", "Mx_Nm", "My_Nm", "Mz_Nm")
MARKER_NOISE = 5e-4  # m
SPEED_SD = 0.2  # m/s
COEFFICIENT_SD = 0.02


def _forward(vehicle, u, n_samples, speed=None):
    v_b = flight_velocity(vehicle) if speed is None else jnp.stack([speed, 0.0 * speed, 0.0 * speed])
    return averaged_wrench(vehicle, u, n_samples, velocity_b=v_b)


def camber_study(vehicle, u=None, n_samples: int = 64):
    """Cycle-averaged lift and thrust (N) with and without camber, and the lift camber adds."""
    u = np.asarray(vehicle.controls.nominal if u is None else u, dtype=float)
    flat = u.copy()
    flat[vehicle.controls.index("camber_scale")] = 0.0
    out = {}
    for name, controls in (("with_camber", u), ("without_camber", flat)):
        w = np.asarray(_forward(vehicle, controls, n_samples))
        out[name] = {"lift_N": float(w[2]), "thrust_N": float(w[0])}
    gain = out["with_camber"]["lift_N"] - out["without_camber"]["lift_N"]
    out["lift_increase_N"] = gain
    out["lift_increase_fraction"] = gain / abs(out["without_camber"]["lift_N"])
    return out


def _perturbed_coefficients(coef, key, sigma, phases):
    """Series sampled, marker noise added (module docstring), refitted: ``(N, 9, 2H + 1)``."""
    grid = np.arange(phases) / phases
    values = evaluate_series(coef, jnp.asarray(grid))  # (N, 9, phases)
    chord = coef[:, 6, :1]  # (N, 1) cycle-mean chord
    root2 = np.sqrt(2.0)
    per_channel = jnp.concatenate([
        jnp.broadcast_to(sigma, (coef.shape[0], 3)),
        jnp.broadcast_to(sigma * root2 / chord, (coef.shape[0], 3)),
        jnp.broadcast_to(sigma * root2, (coef.shape[0], 2)),
        sigma * root2 / chord,
    ], axis=1)
    noise = jax.random.normal(key, values.shape) * per_channel[..., None]
    return fit_series_jax(grid, values + noise, n_harmonics(coef))


def perturbed_vehicle(vehicle, key, scale=1.0, marker_noise=MARKER_NOISE,
                      speed_sd=SPEED_SD, coefficient_sd=COEFFICIENT_SD, phases: int = 32):
    """One Monte Carlo draw: ``(vehicle with refitted series and A, B, C, flight speed)``."""
    k_marker, k_speed, k_coef = jax.random.split(key, 3)
    kin = vehicle.surface.kinematics
    coef = _perturbed_coefficients(kin.coefficients, k_marker, scale * marker_noise, phases)
    model = vehicle.surface.aero.coefficients
    factors = 1.0 + scale * coefficient_sd * jax.random.normal(k_coef, (3,))
    speed = vehicle.flight_speed + scale * speed_sd * jax.random.normal(k_speed, ())
    out = eqx.tree_at(
        lambda v: (v.surfaces[0].kinematics.coefficients, v.surfaces[0].aero.coefficients.lift,
                   v.surfaces[0].aero.coefficients.drag0, v.surfaces[0].aero.coefficients.drag2),
        vehicle, (coef, model.lift * factors[0], model.drag0 * factors[1],
                  model.drag2 * factors[2]))
    return out, speed


def sample_wrenches(vehicle, keys, u=None, n_samples: int = 32, **uncertainty):
    """The cycle-averaged wrench ``(n, 6)`` of each draw of ``keys`` (``jax.vmap``, traceable)."""
    u = vehicle.controls.nominal if u is None else jnp.asarray(u, dtype=float)

    def one(key):
        v, speed = perturbed_vehicle(vehicle, key, **uncertainty)
        return _forward(v, u, n_samples, speed)

    return jax.vmap(one)(keys)


_sample_wrenches = eqx.filter_jit(sample_wrenches)


def check_uncertainty(n, scale, marker_noise, speed_sd, coefficient_sd):
    if int(n) != n or n < 2:
        raise ValueError(f"monte_carlo: n must be an integer ≥ 2, got {n}")
    for name, value in (("scale", scale), ("marker_noise", marker_noise), ("speed_sd", speed_sd),
                        ("coefficient_sd", coefficient_sd)):
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"monte_carlo: {name} must be finite and ≥ 0, got {value}")


def monte_carlo(vehicle, n: int, key, u=None, n_samples: int = 32, scale: float = 1.0,
                marker_noise: float = MARKER_NOISE, speed_sd: float = SPEED_SD,
                coefficient_sd: float = COEFFICIENT_SD, chunk: int | None = None, progress=None):
    """Mean and spread of every cycle-averaged wrench component over ``n`` draws (module docstring).

    Returns ``{"n", "inputs", "mean", "std", "wrenches"}``: ``mean``/``std``
    dicts keyed by :data:`WRENCH_NAMES` (N, N·m), ``wrenches`` the ``(n, 6)`` draws.
    ``chunk`` draws are vmapped at a time (default all; the last chunk padded,
    so one compilation serves every chunk); ``progress(done)`` is called after each.
    """
    check_uncertainty(n, scale, marker_noise, speed_sd, coefficient_sd)
    n = int(n)
    chunk = n if chunk is None else max(1, min(int(chunk), n))
    keys = jax.random.split(key, n)
    sd = {name: jnp.asarray(float(x)) for name, x in (  # traced: one compilation for all
        ("scale", scale), ("marker_noise", marker_noise), ("speed_sd", speed_sd),
        ("coefficient_sd", coefficient_sd))}
    parts = []
    for start in range(0, n, chunk):
        batch = keys[start:start + chunk]
        pad = chunk - batch.shape[0]
        if pad:
            batch = jnp.concatenate([batch, jnp.broadcast_to(batch[:1], (pad,) + batch.shape[1:])])
        parts.append(np.asarray(_sample_wrenches(vehicle, batch, u, int(n_samples), **sd))[
            :chunk - pad])
        if progress is not None:
            progress(min(start + chunk, n))
    w = np.concatenate(parts)
    mean, std = w.mean(axis=0), w.std(axis=0, ddof=1)
    return {"n": int(n),
            "inputs": {"marker_noise_m": scale * marker_noise, "flight_speed_sd_m_s": scale * speed_sd,
                       "coefficient_sd": scale * coefficient_sd,
                       "flight_speed_m_s": float(vehicle.flight_speed)},
            "mean": dict(zip(WRENCH_NAMES, mean.tolist(), strict=True)),
            "std": dict(zip(WRENCH_NAMES, std.tolist(), strict=True)),
            "wrenches": w}


def cycle_forces(vehicle, u=None, n: int = 64):
    """Lift and thrust (N) over one wingbeat in level flight: ``(phase, lift, thrust)``."""
    u = vehicle.controls.nominal if u is None else jnp.asarray(u, dtype=float)
    phase = np.arange(n + 1) / n
    w = np.asarray(eqx.filter_jit(wrench_history)(vehicle, jnp.asarray(phase) * vehicle.period(u),
                                                  u, flight_velocity(vehicle), jnp.zeros(3)))
    return phase, w[:, 2], w[:, 0]
