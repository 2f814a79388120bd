"""The split-cycle MAV's closed-loop manoeuvre: runs, tracking measures and the saturation study.

Evaluation cases (each the within-wingbeat model of :mod:`~flapjax.vehicles.split_cycle_mav.loop`):

=================  ===============================================================
``simple``         ``L = k_L φ̇²``, ``D = k_D φ̇²``, massless wings, ideal drive
``wing_inertia``   ``simple`` with 0.1 g wings (their inertia on the body), adaptive steps
``motor``          ``simple`` + DC motor, gear and four-bar per wing at a supply limit, the
                   0.1 g wing's inertia and drag moment acting back on the motor
``flexible``       blade-element aerodynamics with 0.1 g wings and a passive pitch hinge on
                   each wing, ideal drive, adaptive steps
``enhanced``       ``wing_inertia`` with unsteady strips (:class:`flapjax.aero.unsteady.Wagner`,
                   two wake states per strip): the publication's "enhanced" evaluation
                   model; the controller designed on the quasi-steady model
=================  ===============================================================

Every run starts hovering on the wingbeat's periodic motion (:func:`periodic_start`); a
case with unsteady strips starts on its quasi-steady twin's, its wake states at rest
(:func:`start_state`): at the quasi-steady trim the unsteady wing does not balance the
weight, so no wingbeat of it has the rest state as its mean.

Tracking measures (sampled at the controller's instants, once per wingbeat):
``rms_error_m`` and ``max_error_m`` of ``|p − p_ref|`` (world position of the
body origin against the manoeuvre), ``max_attitude_error_rad`` the largest
rotation angle from the reference attitude (level, reference yaw), and
``saturated_fraction`` the fraction of the motor samples (``SAVES`` per
wingbeat and wing) at which the inner loop's voltage sits at the supply limit.

Measured (full 20 s; :func:`evaluation_cases`): ``simple`` rms 26.9 mm, max 35.6 mm,
attitude 0.12°; ``motor`` at 5 V and 7 V loses the hover: the vehicle tips over and the
flight ends as ``outside_envelope`` (the PD's envelope, body z axis above the horizon) at
0.38 s and 0.36 s, the voltage at the limit 100 % and 88 % of the samples flown; at 12 V
rms 27.5 mm, max 37.5 mm, never at the limit, equal to the unlimited motor.  With 0.05 g
wings on the body (``wing_inertia``, ``wing_mass=5e-5``) rms 32.3 mm, max 44.6 mm,
attitude 1.1°; with the preset's 0.1 g wings the loop loses the hover (a real multiplier
1.08 of the wingbeat map, :func:`hover_multipliers`; critical near 0.062 g) and the flight
ends at 7.8 s; ``flexible`` (pitch frequency 3 ω₀) ends at 0.36 s: at the rigid trim the
flexing wing keeps 60 % of the lift (:mod:`~flapjax.vehicles.split_cycle_mav.flexible`).
``enhanced`` ends at 1.26 s (the publication: "fair"): Wagner's lag of the fitted lift
(the default ``lift="fitted"``) leaves 83.4 % of the weight at the simple model's trim, and
the PD, which has no integral action, does not recover it (the simple model with its lift
scaled by 0.834, ``lift_scale``, falls too, at 1.04 s from rest, while at full lift it holds);
the lag alone, with massless wings, ends at 0.81 s from rest, so no wing mass makes it hold.

The loop is :func:`flapjax.fly`'s: its intervals (:func:`flapjax.flight.run_intervals`, one
wingbeat each, Tsit5 with fixed ``STEPS`` per wingbeat, adaptive with wing inertia) under
:func:`flight_controller`, jitted in chunks of ``CHUNK`` wingbeats (a progress report after
each); the supply limits of a study are one ``vmap``.  A flight that fails (the vehicle
tips over, out of the controller's envelope, or leaves what the solver can integrate) ends
with its :class:`~flapjax.status.Status` and the wingbeat it failed in (``status``,
``t_fail``), and its measures cover the wingbeats flown.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax import flight as fl
from flapjax import status as st
from flapjax.actuators.motor import check_voltage
from flapjax.analysis import periodic_map as pm
from flapjax.control.base import Blend, CosineHold, WingbeatMean
from flapjax.dynamics import rigid_body as rb
from flapjax.frames import quat_to_rotmat, rot_z
from flapjax.status import Status
from flapjax.vehicles.split_cycle_mav.loop import closed_loop_model
from flapjax.vehicles.split_cycle_mav.manoeuvre import (
    DURATION,
    SEGMENTS,
    Manoeuvre,
    controller,
    reference,
)
from flapjax.vehicles.split_cycle_mav.preset import WING_MASS, vehicle
from flapjax.vehicles.split_cycle_mav.start import (  # noqa: F401  (re-exported)
    MAX_STEPS,
    SAVES,
    STEPS,
    periodic_start,
    solver_options,
    start_state,
    wingbeat_mean,
)

#: relative tolerance of the adaptive steps of the cases with wing inertia: their body
#: acceleration jumps at the stroke reversals (the split cycle's φ̈ does), which fixed
#: steps integrate to first order only (``tests/test_split_cycle_loop.py``)
RTOL = 1e-8
CASES = {
    "simple": dict(model="simple", motor=False, flexible=False),
    "wing_inertia": dict(model="simple", motor=False, flexible=False, wing_mass=WING_MASS,
                         rtol=RTOL),
    "motor": dict(model="simple", motor=True, flexible=False),
    "flexible": dict(model="blade_element", motor=False, flexible=True, rtol=RTOL),
    "enhanced": dict(model="simple", motor=False, flexible=False, wing_mass=WING_MASS,
                     rtol=RTOL, unsteady=True),
}
CHUNK = 20  # wingbeats per jitted scan

MANOEUVRE = Manoeuvre()


def check_case(case: str) -> dict:
    if case not in CASES:
        raise ValueError(f"split_cycle_mav closed loop: unknown case {case!r}; valid: {', '.join(CASES)}")
    return CASES[case]


def model_for(case: str = "simple", *, n_strips: int = 8, n_samples: int = 64,
              wing_mass: float | None = None):
    """The closed-loop model of ``case`` (its controller allocated at the case's preset's hover).

    ``wing_mass`` (kg, each wing) replaces the case's own, for the cases with wing inertia.
    """
    c = check_case(case)
    if wing_mass is not None:
        if "wing_mass" not in c and c["model"] == "simple":
            raise ValueError(f"split_cycle_mav closed loop: case {case!r} has massless wings; "
                             "wing_mass applies to 'wing_inertia' and 'flexible'")
        c = {**c, "wing_mass": float(wing_mass)}
    mass = {"wing_mass": c["wing_mass"]} if "wing_mass" in c else {}
    design = vehicle(c["model"], n_strips=n_strips, **mass)  # the control design model
    v = vehicle(c["model"], n_strips=n_strips, unsteady=c.get("unsteady", False), **mass)
    return closed_loop_model(v, controller(design, n_samples=n_samples), motor=c["motor"],
                             flexible=c["flexible"], body_airflow=c["model"] != "simple",
                             rtol=c.get("rtol"))


def flight_controller(model):
    """The loop's controller: the model's :class:`~flapjax.vehicles.split_cycle_mav.manoeuvre.WingbeatPD`
    on the last wingbeat's mean (timed at its middle), its command reached by the raised-cosine
    hold from the trim (:mod:`flapjax.control.base`)."""
    pd = model.controller
    return CosineHold(WingbeatMean(pd, lag=0.5 * model.period), start=pd.u_trim)


def _voltages(model, ys, u_prev, info, t_a, t_b):
    """``(intervals, saves, 2)`` voltages (V) the inner loops apply at the saved instants."""
    u_k = info["u"]
    u_from = jnp.concatenate([u_prev[None], u_k[:-1]])
    saves = ys.shape[1]
    frac = jnp.arange(1, saves + 1) / saves

    def beat(y, a, b, ta, tb):
        path = Blend(a, b, ta, tb - ta)
        return jax.vmap(lambda t, Y: jnp.stack([model.voltage(t, Y, path, s) for s in (0, 1)]))(
            ta + (tb - ta) * frac, y)

    return jax.vmap(beat)(ys, u_from, u_k, t_a, t_b)


@eqx.filter_jit
def _chunk(model, setup, controller, carry, limits, t_a, t_b):
    """The intervals ``[t_a[k], t_b[k]]`` of the loop at every supply limit (one ``vmap``):
    :func:`flapjax.flight.run_intervals`, then the inner loops' voltages."""
    def one(limit, c0):
        m = eqx.tree_at(lambda x: x.voltage_limit, model, limit)
        c, (ys, _, info, status, _, _) = fl.run_intervals(m, setup, controller, MANOEUVRE, None,
                                                          c0, t_a, t_b)
        if model.motor:  # CosineHold's memory: (the law's, the last controls)
            volts = _voltages(m, ys, c0[1][1], info, t_a, t_b)
        else:
            volts = jnp.zeros(ys.shape[:2] + (2,))
        return c, dict(info, volts=volts, status=status)

    return jax.vmap(one)(limits, carry)


def _run(model, carry, limits, beats, steps, saves, chunk, progress=None, first=0):
    """Fly ``beats`` wingbeats from ``carry`` (batched over ``limits``) in jitted chunks of
    ``chunk``: ``(carry, [chunk outputs])``; ``progress(done_s, total_s)`` after each."""
    setup = fl.setup(**solver_options(model, steps, saves))
    controller = flight_controller(model)
    parts = []
    for j in range(math.ceil(beats / chunk)):
        ks = first + j * chunk + np.arange(chunk)
        carry, out = _chunk(model, setup, controller, carry, limits,
                            jnp.asarray(ks * model.period), jnp.asarray((ks + 1) * model.period))
        parts.append(jax.tree.map(np.asarray, out))
        if progress is not None:
            progress(min((j + 1) * chunk, beats) * model.period, beats * model.period)
    return carry, parts


def _start_carry(model, y0, measured, batch):
    c = fl.start_carry(flight_controller(model), MANOEUVRE, jnp.asarray(y0, float), 0.0,
                       measured=jnp.asarray(measured, float))
    return jax.tree.map(lambda x: jnp.broadcast_to(jnp.asarray(x), (batch,) + jnp.shape(x)), c)


def hover_multipliers(model, *, settle: int = 30, steps: int = STEPS, saves: int = SAVES):
    """Floquet multipliers of the closed loop at hover: the eigenvalues, largest modulus first,
    of the Jacobian (``jax.jacfwd``, :func:`flapjax.analysis.periodic_map.floquet_multipliers`)
    of one wingbeat's map of the loop's state (flight and wing states, the last command, the
    sampled wingbeat mean: :func:`flapjax.flight.interval`), taken after ``settle`` wingbeats
    of hover from :func:`periodic_start`, while the reference still rests (``t < 1 s``).

    ``|λ| > 1``: the sampled loop does not hold the hover, whatever the averaged model says.
    The lateral position (no input moves it) is neutral: a pair ``λ = 1``.  The hover is not
    exactly periodic (the wing phases drift against the controller's clock), so the multipliers
    are those of the wingbeat map at the settled state.
    """
    t_rest = SEGMENTS[0][0]
    if not 0 < settle * model.period < t_rest:
        raise ValueError(f"hover_multipliers: settle = {settle} wingbeats must end within the "
                         f"hover before {t_rest:g} s ({t_rest / model.period:.0f} wingbeats)")
    rest = model.initial_state()
    carry = _start_carry(model, periodic_start(model, steps=steps, saves=saves), rest, 1)
    carry, _ = _run(model, carry, jnp.asarray([jnp.inf]), int(settle), steps, saves, int(settle))
    y, (_, u_prev), meas, _, _ = jax.tree.map(lambda x: x[0], carry)
    n = rest.shape[0]
    setup = fl.setup(**solver_options(model, steps, saves, forward=True))
    controller = flight_controller(model)
    times = (jnp.asarray(settle * model.period), jnp.asarray((settle + 1) * model.period))

    def beat(x, _):
        c = (x[:n], (None, x[n:n + 6]), x[n + 6:], Status.successful, jnp.asarray(jnp.inf))
        (y, (_, u), mean, _, _), _ = fl.interval(model, setup, controller, MANOEUVRE, None, c, times)
        return jnp.concatenate([y, u, mean])

    x = jnp.concatenate([y, u_prev, meas])
    mult = eqx.filter_jit(pm.floquet_multipliers)(beat, x)
    return np.asarray(mult.multipliers)


def _limits(voltages):
    out = []
    for v in voltages:
        check_voltage(v)
        out.append(np.inf if v is None else float(v))
    return np.asarray(out)


def fly(model, duration: float = DURATION, voltages=(None,), *, steps: int = STEPS,
        saves: int = SAVES, chunk: int = CHUNK, progress=None, y0=None) -> dict:
    """Fly the manoeuvre for ``duration`` s at each supply limit (one ``vmap`` over them).

    The loop is :func:`flapjax.fly`'s (:func:`flapjax.flight.run_intervals`, in jitted
    chunks of ``chunk`` wingbeats) with :func:`flight_controller`.  Returns NumPy arrays
    with a leading axis over ``voltages``: ``t`` (wingbeat starts, s; unbatched),
    ``state`` (the rigid states the controller saw), ``t_state`` (the times it read the
    reference at), ``u`` (its commands), ``clipped``, ``volts`` (``(beats, saves, 2)``, V),
    ``status`` (:class:`~flapjax.status.Status` names: ``successful``, or why the flight
    failed — a vehicle that falls out of the model's range ends as ``nonfinite`` or
    ``max_steps_reached``) and ``t_fail`` (s, the failed wingbeat's start; ``inf`` if
    none).  ``progress(done_s, total_s)`` after each chunk.  ``y0``: the starting state;
    default :func:`start_state` (hovering on the wingbeat's periodic motion), whose
    wingbeat mean, the rest state, is the controller's first sample.  A given ``y0`` is
    its own first sample.
    """
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be a positive number of seconds, got {duration!r}")
    lims = _limits(voltages)
    n_beats = math.ceil(duration / model.period - 1e-9)
    rest = model.initial_state()
    if y0 is None:
        y0, meas0 = start_state(model, steps=steps, saves=saves), rest
    else:
        y0 = jnp.asarray(y0, dtype=float)
        if y0.shape != rest.shape:
            raise ValueError(f"y0 must have shape {rest.shape}, got {y0.shape}")
        meas0 = y0
    carry = _start_carry(model, y0, meas0, len(lims))
    carry, parts = _run(model, carry, jnp.asarray(lims), n_beats, steps, saves, int(chunk),
                        progress)
    out = {k: np.concatenate([p[k] for p in parts], axis=1)[:, :n_beats]
           for k in ("state", "t", "u", "clipped", "volts")}
    out["t_state"] = out.pop("t")
    out["state"] = out["state"][..., :rb.RIGID_SIZE]
    failed = ~np.asarray(st.ok(carry[3]))
    out["status"] = [str(st.name(st.index(carry[3], k))) for k in range(len(lims))]
    out["t_fail"] = np.where(failed, np.asarray(carry[4]), np.inf)
    out["t"] = np.arange(n_beats) * model.period
    out["period"] = model.period
    out["voltages"] = list(voltages)
    return out


def measures(run: dict, index: int = 0) -> dict:
    """Tracking measures (module docstring) of run ``index`` of :func:`fly`'s result, over the
    wingbeats flown; ``status`` and ``t_fail_s`` (``None`` if the whole horizon was flown)
    say whether and when the flight failed."""
    t_fail = float(run["t_fail"][index])
    flown = run["t"] < t_fail
    t, state = run["t_state"][index][flown], run["state"][index][flown]
    (p_ref, _, _), (yaw_ref, _, _) = reference(t)
    err = np.linalg.norm(state[:, :3] - np.asarray(p_ref), axis=1)
    R = np.asarray(jax.vmap(quat_to_rotmat)(jnp.asarray(state[:, 3:7])))
    R_ref = np.asarray(jax.vmap(rot_z)(jnp.asarray(yaw_ref)))
    cos = (np.einsum("nij,nij->n", R_ref, R) - 1.0) / 2.0
    att = np.arccos(np.clip(cos, -1.0, 1.0))
    volt = run["voltages"][index]
    v = run["volts"][index][flown]
    sat = 0.0 if volt is None else float(np.mean(np.abs(v) >= float(volt) * (1 - 1e-9)))
    return {"status": run["status"][index],
            "t_fail_s": None if np.isinf(t_fail) else t_fail,
            "rms_error_m": float(np.sqrt(np.mean(err**2))),
            "max_error_m": float(np.max(err)),
            "max_attitude_error_rad": float(np.max(att)),
            "saturated_fraction": sat,
            "clipped_fraction": float(np.mean(run["clipped"][index][flown]))}


def saturation_study(voltages=(5, 7, 12, None), *, duration: float = DURATION, model=None,
                     progress=None, **options) -> dict:
    """``{voltage: measures}`` of the ``motor`` case at each supply limit (``None``: unsaturated).

    One batched run (``vmap`` over the limits); ``options`` go to :func:`fly`.
    """
    voltages = tuple(voltages)
    _limits(voltages)
    model = model_for("motor") if model is None else model
    run = fly(model, duration, voltages, progress=progress, **options)
    return {v: measures(run, k) for k, v in enumerate(voltages)}


def evaluation_cases(*, duration: float = DURATION, voltages=(5, 7, 12, None), progress=None,
                     **options) -> dict:
    """Measures of every case: ``{label: measures}`` (the motor case once per supply limit)."""
    out = {}
    for label, case, mass in (("simple", "simple", None), ("wing_inertia", "wing_inertia", None),
                              ("wing_inertia 0.05 g", "wing_inertia", 0.5 * WING_MASS),
                              ("flexible", "flexible", None), ("enhanced", "enhanced", None)):
        run = fly(model_for(case, wing_mass=mass), duration, progress=progress, **options)
        out[label] = measures(run)
    for v, m in saturation_study(voltages, duration=duration, progress=progress, **options).items():
        out[f"motor {'unsaturated' if v is None else f'{v:g} V'}"] = m
    return out
