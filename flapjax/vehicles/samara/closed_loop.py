"""The samara's NDI/INDI loop closed on the full and the averaged models; step metrics.

:func:`lateral_step` runs the controller of :mod:`flapjax.vehicles.samara.controller`
on the full spinning model (:mod:`flapjax.vehicles.samara.dynamics`), held
thrusts over each control period, classical RK4 steps (diffrax) between samples;
:func:`floquet_exponents` linearises that sampled loop over one revolution;
:func:`reduced_lateral_step` and :func:`averaged_closed_loop_eigenvalues` close
the lateral loop on the averaged model.  :func:`simulate_doc` is the run that
``flapjax simulate samara`` prints.
"""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import scipy.linalg

from flapjax import flight as fl
from flapjax.analysis import periodic_map as pm
from flapjax.dynamics.stepping import ClassicalRK4, held_step
from flapjax.simulate import check_horizon, simulate
from flapjax.status import Status
from flapjax.vehicles.samara.controller import (
    CONTROL_DT,
    ControllerMemory,
    NDIController,
    NDIGains,
    _averaged_matrices,
    averaged_plant,
    lateral_force,
)
from flapjax.vehicles.samara.dynamics import (
    FlightParameters,
    LumpedModel,
    StepReference,
    flight_parameters,
    hover_state,
)
from flapjax.vehicles.samara.preset import spinning_inertia
from flapjax.vehicles.samara.preset import vehicle as samara_vehicle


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

    :func:`flapjax.simulate` of the :class:`~flapjax.vehicles.samara.dynamics.LumpedModel`
    under the :class:`~flapjax.vehicles.samara.controller.NDIController`, thrusts held over
    each control period, two classical RK4 steps per period, in jitted chunks of ``chunk_s``
    seconds (default: one chunk), calling ``progress(t_done, t_final)`` after each.  Returns a
    dict of NumPy arrays at the sample instants: ``t`` (s), ``y`` (n, 13) states,
    ``thrusts`` (n, 2) N, ``force`` (n, 2) the virtual input, ``saturated`` (n,) bool,
    ``reference`` (n, 3) m.
    """
    gains = NDIGains() if gains is None else gains
    step = _check_run(altitude, t_step, t_final, step)
    n = int(round(t_final / gains.dt))
    if n < 1:
        raise ValueError(f"lateral_step: t_final = {t_final!r} s is shorter than one period")
    t = np.arange(n) * gains.dt
    ref = StepReference(float(altitude), jnp.asarray(step), float(t_step))
    y0, _ = hover_state(prm, (0.0, 0.0, altitude))
    tr = simulate(LumpedModel(prm), y0, n * gains.dt, controller=NDIController(prm, gains),
                  reference=ref, control_dt=gains.dt, saves_per_interval=1,
                  solver=ClassicalRK4(), steps=2, chunk_time=n * gains.dt if chunk_s is None
                  else chunk_s, progress=progress)
    refs = np.zeros((n, 3))
    refs[:, 2] = altitude
    refs[t >= t_step, 0:2] = step
    return {"t": t, "y": tr.y[:-1], "thrusts": tr.u[1:], "force": tr.info["force"],
            "saturated": tr.info["saturated"], "reference": refs, "t_step": float(t_step),
            "gains": gains.to_dict()}


@eqx.filter_jit
def _monodromy(prm, gains, n):
    """Floquet analysis (:func:`flapjax.analysis.periodic_map.floquet_multipliers`) of one
    revolution of the sampled loop at the hover at 1 m: ``n`` control intervals of
    :func:`flapjax.fly` (:func:`flapjax.flight.run_intervals`, two classical RK4 steps each,
    forward mode), state ``(y, f₁, f₂, f₃)`` (the controller's memory).

    A full turn maps the quaternion to ``±q``; the map returns it with the start's sign
    (``jnp.sign`` has zero derivative, so the monodromy's quaternion rows take that sign).
    """
    y0, _ = hover_state(prm, (0.0, 0.0, 1.0))
    ref = jnp.array([0.0, 0.0, 1.0])
    model, ctrl = LumpedModel(prm), NDIController(prm, gains)
    setup = fl.setup(ClassicalRK4(), saves=1, steps=2, adjoint=diffrax.ForwardMode())
    t_a = gains.dt * jnp.arange(n)

    def revolution(z, _):
        mem = ControllerMemory(z[13:15], z[15:17], z[17:19])
        carry = (z[:13], mem, z[:13], Status.successful, jnp.asarray(jnp.inf))
        (y, mem, _, _, _), _ = fl.run_intervals(model, setup, ctrl, ref, None, carry, t_a,
                                                t_a + gains.dt)
        z1 = jnp.concatenate([y, mem.f1, mem.f2, mem.f3])
        return z1.at[6:10].multiply(jnp.sign(z1[6] / z[6]))

    return pm.floquet_multipliers(revolution, jnp.concatenate([y0, jnp.zeros(6)]))


def floquet_exponents(prm: FlightParameters, gains: NDIGains | None = None, *,
                      steps_per_revolution: int = 50):
    """Floquet exponents (1/s) of the sampled closed loop on the full spinning model.

    The hover at 1 m is a periodic orbit of the loop; with the control period
    set to one revolution ``2π/|Ω*|`` over ``steps_per_revolution`` (the gains'
    ``dt`` is replaced), the Jacobian of one revolution of the discrete loop
    (``jax.jacfwd`` through controller and integrator,
    :func:`flapjax.analysis.periodic_map.floquet_multipliers`) is its monodromy
    matrix, and ``log(μ)/T`` its exponents.  Returned sorted by real part,
    without the neutral spin-phase exponent (``|λ| < 1e-7``) and the
    quaternion-norm direction the normalisation removes (``μ = 0``).  The loop
    is asymptotically stable iff all real parts are negative.
    """
    gains = NDIGains() if gains is None else gains
    n = int(steps_per_revolution)
    if n < 8:
        raise ValueError(f"floquet_exponents: steps_per_revolution must be ≥ 8, got {n}")
    period = 2.0 * np.pi / abs(float(prm.hover_spin))
    gains = NDIGains(gains.altitude, gains.lateral, gains.output_height, period / n)
    mu = np.asarray(_monodromy(prm, gains, n).multipliers)
    mu = mu[np.abs(mu) > 1e-12].astype(complex)
    lam = np.log(mu) / period
    lam = lam[np.abs(lam) > 1e-7]
    return lam[np.argsort(-lam.real)]


def _design_state(x8):
    return jnp.concatenate([x8[0:2], x8[4:8]])


@eqx.filter_jit
def _reduced_loop(prm, gains, refs):
    dt = gains.dt

    def body(carry, p_d):
        x, mem = carry
        f = lateral_force(prm, gains, _design_state(x), prm.hover_spin, mem, p_d)
        x1 = held_step(lambda t, z, force: averaged_plant(prm, z, force), x, f, dt)
        return (x1, mem.push(f)), (x, f)

    _, out = jax.lax.scan(body, (jnp.zeros(8), ControllerMemory.zeros()), refs)
    return out


def reduced_lateral_step(prm: FlightParameters, gains: NDIGains | None = None, *,
                         step=(0.2, 0.0), t_step=1.0, t_final=10.0):
    """The lateral loop on the averaged model (:func:`averaged_plant`; one RK4 step, force held).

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


def averaged_closed_loop_eigenvalues(prm: FlightParameters, gains: NDIGains | None = None):
    """Continuous-equivalent eigenvalues ``log(z)/Δt`` of the sampled loop on the averaged model.

    :func:`averaged_plant` under the lateral law with the force held over each
    period (exact discretisation); state ``(x, f_{k−1}, f_{k−2}, f_{k−3})``;
    sorted by real part, without ``z = 0`` (memory the law ignores).
    """
    gains = NDIGains() if gains is None else gains
    a, b = (np.asarray(m) for m in _averaged_matrices(prm))
    dt = gains.dt
    big = np.zeros((10, 10))
    big[:8, :8], big[:8, 8:] = a, b
    e = scipy.linalg.expm(big * dt)
    phi, gam = e[:8, :8], e[:8, 8:]

    k = np.asarray(_law_gain(prm, gains))  # f_k = k @ (x, f1, f2, f3)
    m = np.zeros((14, 14))
    m[:8] = np.concatenate([phi, np.zeros((8, 6))], axis=1) + gam @ k
    m[8:10] = k
    m[10:12, 8:10] = np.eye(2)
    m[12:14, 10:12] = np.eye(2)
    z = np.asarray(pm.eigenvalues(m)).astype(complex)  # the multipliers of one control period
    lam = np.log(z[np.abs(z) > 1e-12]) / dt  # z = 0: memory slots the law does not use
    return lam[np.argsort(-lam.real)]


@eqx.filter_jit
def _law_gain(prm, gains):
    def law(z):
        mem = ControllerMemory(z[8:10], z[10:12], z[12:14])
        return lateral_force(prm, gains, _design_state(z[:8]), prm.hover_spin, mem, jnp.zeros(2))

    return jax.jacfwd(law)(jnp.zeros(14))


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


SIM_DEFAULT_DURATION = 15.0  # s
SIM_ALTITUDE = 1.0  # m
SIM_T_STEP = 1.0  # s
SIM_MAX_STEP = 2.0  # m, the largest lateral step accepted
SIM_SAVE_EVERY = 10  # control periods between saved samples in --json


def simulate_doc(duration=SIM_DEFAULT_DURATION, step=0.2, *, n_strips=None, progress=None):
    """Closed-loop step on the full spinning model: ``(run, metrics, document)`` in SI."""
    for name, value in (("duration", duration), ("step", step)):
        if not np.isfinite(value):
            raise ValueError(f"--{name} must be finite, got {value}")
    if not duration > SIM_T_STEP:
        raise ValueError(f"--duration must exceed the step time {SIM_T_STEP:g} s, got {duration}")
    if step == 0.0:
        raise ValueError("--step must be non-zero (m)")
    if abs(step) > SIM_MAX_STEP:
        raise ValueError(f"--step {step:g} m: the lateral reference step is in metres; at most "
                         f"±{SIM_MAX_STEP:g} m keeps the near-hover model of the NDI/INDI design "
                         f"valid (for {step:g} mm give --step {step * 1e-3:g})")
    check_horizon(int(round(duration / CONTROL_DT)), CONTROL_DT, 16)
    v = samara_vehicle() if n_strips is None else samara_vehicle(n_strips=n_strips)
    prm = flight_parameters(v, J=spinning_inertia().diagonal())
    gains = NDIGains()
    run = lateral_step(prm, gains, altitude=SIM_ALTITUDE, step=(step, 0.0),
                       t_step=SIM_T_STEP, t_final=duration,
                       chunk_s=min(1.0, duration / 20), progress=progress)
    metrics = step_metrics(run)
    k = slice(None, None, SIM_SAVE_EVERY)
    doc = {
        "vehicle": "samara", "controller": "ndi", "model": "full spinning model, component inertia",
        "duration_s": float(duration), "step_m": float(step), "t_step_s": SIM_T_STEP,
        "altitude_m": SIM_ALTITUDE, "gains": gains.to_dict(),
        "inertia_kg_m2": np.asarray(prm.J).tolist(),
        "hover_spin_rate_rad_s": float(-prm.hover_spin),
        "hover_thrust_each_N": float(prm.hover_thrust),
        "metrics": {key: (bool(x) if isinstance(x, (bool, np.bool_)) else float(x))
                    for key, x in metrics.items()},
        "units": {"t": "s", "position_w": "m", "thrusts": "N", "force": "N",
                  "tilt": "rad", "settling_time_s": "s, 2 % band"},
        "sample_dt_s": gains.dt * SIM_SAVE_EVERY,
        "t": run["t"][k].tolist(), "position_w": run["y"][k, 0:3].tolist(),
        "reference_w": run["reference"][k].tolist(), "thrusts": run["thrusts"][k].tolist(),
        "force": run["force"][k].tolist(), "tilt": tilt(run)[k].tolist(),
    }
    return run, metrics, doc


def step_figure(run, title=None):
    """Position, altitude error, tilt and propeller thrusts against time."""
    from flapjax.figures import pyplot, styled

    @styled
    def draw():
        plt = pyplot()
        t, y, ref = run["t"], run["y"], run["reference"]
        fig, axes = plt.subplots(4, 1, figsize=(6.4, 7.6), sharex=True)
        for k, lab in enumerate("xy"):
            axes[0].plot(t, y[:, k] * 1e3, color=f"C{k}", label=f"{lab}")
            axes[0].plot(t, ref[:, k] * 1e3, "--", color=f"C{k}", lw=0.9,
                         label=f"{lab} reference")
        axes[0].set_ylabel("position, world axes (mm)")
        axes[0].legend(ncols=2)
        axes[1].plot(t, (y[:, 2] - ref[:, 2]) * 1e3)
        axes[1].set_ylabel("altitude error (mm)")
        axes[2].plot(t, np.degrees(tilt(run)))
        axes[2].set_ylabel("tilt of the spin axis (deg)")
        for k in range(2):
            axes[3].plot(t, run["thrusts"][:, k] * 1e3, lw=0.6, label=f"propeller {k + 1}")
        axes[3].set_ylabel("propeller thrust (mN)")
        axes[3].set_xlabel("time (s)")
        axes[3].legend(ncols=2)
        step = float(np.max(np.abs(ref[-1, :2] - ref[0, :2])))
        fig.suptitle(title or f"samara: {step * 1e3:g} mm lateral step at t = {SIM_T_STEP:g} s, "
                              "NDI/INDI on the full spinning model")
        return fig

    return draw()
