"""``identify``: fit a preset's physical parameters to measured forces or flights.

The data's layouts (force tables, force series, trajectories) and their
readers are in :mod:`flapjax.study.identify_data`.

The model of each sample is :func:`~flapjax.analysis.averaging.averaged_wrench` (a
series: :func:`~flapjax.analysis.averaging.tethered_wrench_series`, on the actuators'
periodic steady state where the vehicle has one) of the vehicle rebuilt by its preset's
traceable builder (:mod:`flapjax.vehicles.parameters`) with the free parameters set. The
fit (:func:`identify`) is weighted least squares by Levenberg–Marquardt
(:mod:`flapjax.study.least_squares`: iterated from the host on the one compiled
linearisation that also gives the covariance) on the residual ``w_c (model − data)``, in
the logarithm of each free parameter that starts positive (it stays positive: a trial
step cannot make a hinge stiffness or a damping negative) and in the parameter scaled by
its starting value otherwise; the Jacobian used for the covariance is ``jax.jacfwd`` of
the residual at the solution (exact, through the actuators' periodic steady state where
the vehicle has one).

Weights and standard errors.  With ``weights=None`` each channel's noise level
is estimated: a first fit weights every channel by ``1/RMS`` of its data; the
residual RMS of each channel ``σ_c`` then weights the second fit, ``w_c = 1/σ_c``, ``σ_c``
floored at 1e-9 of the largest RMS of its unit group (a channel that is zero by
symmetry has a round-off residual, not an exact one).  Given
``weights`` (channel → weight, relative; missing channels weight 0) they are
used as they are.  The covariance is the Gauss–Newton one, ``s² (JᵀJ)⁻¹`` of
the weighted residual, scaled by its residual variance ``s² = Σr²/(n − p)``,
and mapped back to the parameters' units.

Identifiability.  Before fitting, and at the solution, the weighted Jacobian's
singular values are checked: a condition number above :data:`MAX_CONDITION`
(or a zero singular value) is refused, naming the parameters that make up the
weakest direction and the condition number.
"""

from __future__ import annotations

import dataclasses
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax import status as st
from flapjax.analysis.averaging import averaged_wrench, tethered_wrench_series
from flapjax.analysis.effectiveness import WRENCH_NAMES, WRENCH_UNITS
from flapjax.study.identify_data import (  # noqa: F401  (the data's readers, re-exported)
    FLIGHT_NAMES,
    FLIGHT_UNITS,
    flight_record,
    load_forces,
    phases_of,
    read_data,
    read_flight,
    series_dataset,
    trajectory_dataset,
)
from flapjax.study.least_squares import levenberg_marquardt
from flapjax.text import table
from flapjax.vehicles import parameters as preset_parameters

MAX_CONDITION = 1e8  # of the weighted, scaled Jacobian
RTOL = ATOL = 1e-10
MAX_STEPS = 100


@dataclasses.dataclass(frozen=True)
class Identification:
    """The fit: ``values`` and ``std`` (dicts by name, the parameters' units), ``correlation``
    (``names`` × ``names``), ``residual_rms`` per channel (its unit), ``status``."""

    names: tuple[str, ...]
    values: dict
    std: dict
    correlation: np.ndarray
    covariance: np.ndarray
    residual_rms: dict
    status: st.Status
    condition: float
    units: dict
    initial: dict
    n_data: int
    steps: int
    predicted: np.ndarray  # (n_design, 6), a series (n_design, n_phase, 6), at the solution
    residuals: np.ndarray  # the same shape: data − model
    channels: tuple[str, ...] = WRENCH_NAMES  # the data's channels (a flight: FLIGHT_NAMES)
    channel_units: tuple[str, ...] = WRENCH_UNITS

    @property
    def converged(self) -> bool:
        return bool(st.ok(self.status))

    def as_dict(self) -> dict:
        return {"free": list(self.names), "values": self.values, "std": self.std,
                "units": self.units, "initial": self.initial,
                "correlation": np.asarray(self.correlation).tolist(),
                "residual_rms": self.residual_rms,
                "residual_units": dict(zip(self.channels, self.channel_units, strict=True)),
                "status": st.name(self.status), "converged": self.converged,
                "condition_number": self.condition, "n_data": self.n_data, "steps": self.steps}

    def summary(self) -> str:
        rows = [(n, f"{self.initial[n]:.6g}", f"{self.values[n]:.6g}", f"{self.std[n]:.3g}",
                 self.units[n] or "-") for n in self.names]
        text = table(["parameter", "start", "fitted", "std", "unit"], rows)
        rms = ", ".join(f"{c} {v:.3g} {u}" for (c, v), u in
                        zip(self.residual_rms.items(), self.channel_units, strict=True))
        corr = ""
        if len(self.names) > 1:
            corr = "\ncorrelation:\n" + table(["", *self.names], [
                (n, *(f"{x:+.3f}" for x in row)) for n, row in zip(self.names, self.correlation,
                                                                   strict=True)])
        return (f"{text}{corr}\nresidual RMS: {rms}\nstatus: {st.describe(self.status)}; "
                f"{self.steps} steps; condition number {self.condition:.3g}; "
                f"{self.n_data} data values")


# --- the model ----------------------------------------------------------------------------

def _parameters(vehicle, free):
    """``(build, base, names, units)``: the preset rebuild for override names, or the leaf
    replacement for a selector."""
    if callable(free):
        return preset_parameters.leaf_builder(vehicle, free)
    build, base = preset_parameters.builder(vehicle)
    names = _free_names(vehicle, free)
    table_ = preset_parameters.parameters(vehicle)
    return build, base, names, {k: table_[k].unit for k in names}


def _free_names(vehicle, free) -> tuple[str, ...]:
    if isinstance(free, str):
        free = (free,)
    free = tuple(free)
    if not free:
        raise ValueError("free must name at least one parameter")
    table_ = preset_parameters.parameters(vehicle)
    unknown = [n for n in free if n not in table_]
    if unknown:
        raise ValueError(f"free: unknown parameter(s) {', '.join(unknown)} of "
                         f"{vehicle.origin.preset}; valid: {', '.join(table_)}")
    if len(set(free)) != len(free):
        raise ValueError(f"free names a parameter twice: {free}")
    nonfloat = [n for n in free if n not in vehicle.origin.values]
    if nonfloat:
        raise ValueError(f"free: {', '.join(nonfloat)} is not a number (a switch or a tuple) "
                         "and cannot be fitted")
    return free


class _Model(eqx.Module):
    """Weighted residual ``w (model(θ(x)) − data)``, flattened, as a function of the fit's
    unknowns ``x``: ``θ = θ₀ exp(x)`` for a parameter that starts positive (it stays
    positive), ``θ = |θ₀| x`` (or ``x``) otherwise.  A non-finite model value (a trial step
    where the actuators' steady state does not exist) is a large residual, so the step is
    rejected."""

    build: object = eqx.field(static=True)
    names: tuple[str, ...] = eqx.field(static=True)
    n_samples: int = eqx.field(static=True)
    positive: tuple[bool, ...] = eqx.field(static=True)
    phase: tuple | None = eqx.field(static=True)  # a series' phase grid, None for averages
    scale: jnp.ndarray
    us: jnp.ndarray
    data: jnp.ndarray
    weights: jnp.ndarray  # (6,)
    flight: object = None  # a trajectory's _Flight, None for forces

    def theta(self, x):
        return jnp.stack([self.scale[k] * (jnp.exp(x[k]) if pos else x[k])
                          for k, pos in enumerate(self.positive)])

    def predict(self, x):
        theta = self.theta(x)
        v = self.build({n: theta[k] for k, n in enumerate(self.names)})
        if self.flight is not None:
            return self.flight.poses(v)
        if self.phase is None:
            return jax.lax.map(lambda u: averaged_wrench(v, u, self.n_samples), self.us)
        return jax.lax.map(lambda u: tethered_wrench_series(v, u, self.phase), self.us)

    def weighed(self, predicted):
        """The weighted residual of a prediction, flattened (a non-finite entry large)."""
        w = self.weights.reshape((1,) * (self.data.ndim - 1) + (6,))
        r = ((predicted - self.data) * w).reshape(-1)
        return jnp.where(jnp.isfinite(r), r, 1e10)

    def residual(self, x, args=None):
        return self.weighed(self.predict(x))


@eqx.filter_jit
def _linearised(model, x):
    """``(∂r/∂x, r, prediction)`` at ``x`` from one forward pass: one compiled program for the
    identifiability check at the start and for the fit's covariance at the solution."""
    def f(z):
        p = model.predict(z)
        r = model.weighed(p)
        return r, (r, p)

    jac, (r, p) = jax.jacfwd(f, has_aux=True)(x)
    return jac, r, p


def _fit(model, x0):
    """``(x, result, steps)``: the fit from ``x0``, iterated from the host on
    :func:`_linearised` (:mod:`flapjax.study.least_squares`)."""
    lin = lambda X: tuple(a[None] for a in _linearised(model, jnp.asarray(X[0]))[:2])  # noqa: E731
    X, results, steps = levenberg_marquardt(lin, np.asarray(x0), rtol=RTOL, atol=ATOL,
                                            max_steps=MAX_STEPS)
    return jnp.asarray(X[0]), results[0], steps


@eqx.filter_jit
def _linearised_batch(model, X, forces):
    """:func:`_linearised`'s ``(∂r/∂x, r)`` at each row of ``X``, each with its own data."""
    return jax.vmap(lambda x, y: _linearised(eqx.tree_at(lambda m: m.data, model, y), x)[:2])(
        X, forces)


def monte_carlo(vehicle, data, free, forces, *, weights, n_samples=None, controller=None,
                start=None, flight_steps=None) -> np.ndarray:
    """The fit repeated on each table of ``forces`` ``(draws, *data shape)`` (the data's
    channels and units; a trajectory: its samples after the first) with fixed ``weights``,
    every draw one problem of one batched fit (its linearisation ``jax.vmap``ped over the
    draws): ``(draws, len(free))`` fitted values, to set a Monte Carlo spread beside the
    Gauss–Newton standard errors.  ``start``: name → value to start every fit from (default
    the vehicle's values; the reference fit's values save most of the iterations)."""
    build, base, names, _ = _parameters(vehicle, free)
    model, y, channels, _ = _model(vehicle, data, names, base, build, n_samples, controller,
                                   flight_steps)
    x0 = _unknowns(base, names)[3]
    if start is not None:
        theta = jnp.asarray([float(start[n]) for n in names])
        x0 = jnp.where(jnp.asarray(model.positive), jnp.log(theta / model.scale), theta / model.scale)
    model = eqx.tree_at(lambda m: m.weights, model, jnp.asarray(_given_weights(weights, channels)))
    forces = jnp.asarray(forces, dtype=float)
    xs, _, _ = levenberg_marquardt(lambda X: _linearised_batch(model, jnp.asarray(X), forces),
                                   np.broadcast_to(np.asarray(x0), (forces.shape[0], x0.size)),
                                   rtol=RTOL, atol=ATOL, max_steps=MAX_STEPS)
    return np.asarray(jax.vmap(model.theta)(jnp.asarray(xs)))


def _refuse_if_unidentifiable(jac, names, where: str) -> float:
    s, vt = np.linalg.svd(np.asarray(jac), full_matrices=False)[1:]
    cond = float(s[0] / s[-1]) if s[-1] > 0 else math.inf
    if not cond <= MAX_CONDITION:
        weak = vt[-1] / np.max(np.abs(vt[-1]))
        who = [f"{n} ({w:+.2f})" for n, w in zip(names, weak, strict=True) if abs(w) > 0.1]
        raise ValueError(
            f"the parameters {', '.join(who)} cannot be told apart from these data {where}: "
            f"the weighted Jacobian's condition number is {cond:.3g} (limit "
            f"{MAX_CONDITION:.0e}); fix some of them, or add samples that move them differently")
    return cond


def _unknowns(base, names):
    """``(θ₀, scale, positive, x₀)``: the starting values and the fit's unknowns at them."""
    theta0 = np.array([float(base[n]) for n in names])
    scale = np.where(theta0 != 0.0, np.abs(theta0), 1.0)
    positive = tuple(bool(t > 0) for t in theta0)
    x0 = jnp.asarray(np.where(positive, 0.0, theta0 / scale))
    return theta0, scale, positive, x0


def _noise_floor(y) -> np.ndarray:
    """Per channel, 1e-9 × the largest data RMS of its unit group (forces, moments): a channel
    that is zero by symmetry, whose residual is round-off, is not weighted as exact."""
    rms = _channel_rms(y)
    group = np.array([rms[:3].max()] * 3 + [rms[3:].max()] * 3)
    return 1e-9 * np.where(group > 0, group, 1.0)


def _channel_rms(y):
    """RMS of each channel (the last axis) over every sample."""
    return np.sqrt(np.mean(np.asarray(y).reshape(-1, 6) ** 2, axis=0))


def _rule(data, n_samples):
    """``(n_samples, phase grid)``: the averaging rule of a force table (0 and the grid for a
    series, whose phases are the data's own)."""
    phase = phases_of(data)
    if phase is not None:
        return 0, tuple(phase.tolist())
    if n_samples is None:
        n_samples = data.attrs.get("n_samples")
        if n_samples is None:
            raise ValueError("data has no n_samples attribute; pass n_samples= (the averaging "
                             "rule the forces were measured or computed with)")
    return int(n_samples), None


def _model(vehicle, data, names, base, build, n_samples, controller, flight_steps=None):
    """``(model with unit weights, data array, channels, units)`` for the kind of ``data``."""
    _, scale, positive, _ = _unknowns(base, names)
    if "time" in data.dims:
        u, y = read_flight(vehicle, data)
        flight = flight_record(vehicle, data, u, y, controller, flight_steps)
        y, channels, units = y[1:], FLIGHT_NAMES, FLIGHT_UNITS
        n_samples, phase, us = 0, None, np.zeros((1, vehicle.controls.size))
    else:
        if controller is not None:
            raise ValueError("controller= belongs to a trajectory (data with a time dimension)")
        n_samples, phase = _rule(data, n_samples)
        us, y = read_data(vehicle, data)
        flight, channels, units = None, WRENCH_NAMES, WRENCH_UNITS
    model = _Model(build, names, n_samples, positive, phase, jnp.asarray(scale), jnp.asarray(us),
                   jnp.asarray(y), jnp.ones(6), flight)
    return model, y, channels, units


def _given_weights(weights, channels):
    unknown = set(weights) - set(channels)
    if unknown:
        raise ValueError(f"weights: unknown channel(s) {sorted(unknown)}; channels "
                         f"{', '.join(channels)}")
    w = np.array([float(weights.get(c, 0.0)) for c in channels])
    if np.any(~np.isfinite(w)) or np.any(w < 0) or not np.any(w > 0):
        raise ValueError(f"weights must be finite, ≥ 0 and not all 0, got {weights}")
    return w


def identify(vehicle, data, free, *, n_samples=None, weights=None, throw=True,
             controller=None, flight_steps=None) -> Identification:
    """Fit the parameters ``free`` to ``data``: override names of ``vehicle``'s preset (each
    sample's vehicle rebuilt by its traceable builder), or a selector ``vehicle -> leaf``
    (or a tuple of leaves) of array leaves, every element one unknown named ``leaf{k}`` or
    ``leaf{k}[j]`` (the vehicle's other leaves kept; any preset).

    ``data``: cycle-averaged forces, tethered force series or a free-flight trajectory
    (module docstring); ``n_samples``: the averaging rule of a force table, by default the
    data's ``n_samples`` attribute (a series and a trajectory need none); ``controller``:
    the law that flew a trajectory recorded without its controls; ``flight_steps``: equal
    solver steps per sample interval of a trajectory's model flight (default adaptive,
    :func:`flapjax.fly`'s tolerances); ``weights``: channel → weight, or
    ``None`` to estimate each channel's noise.  ``throw``: raise
    :class:`~flapjax.status.ConvergenceError` if the fit does not converge (else see
    ``status``).  Unidentifiable sets are always refused (``ValueError``).
    """
    build, base, names, units = _parameters(vehicle, free)
    model, y, channels, channel_units = _model(vehicle, data, names, base, build, n_samples,
                                               controller, flight_steps)
    theta0, _, _, x0 = _unknowns(base, names)
    if weights is None:
        rms = _channel_rms(y)
        w = 1.0 / np.maximum(rms, 1e3 * _noise_floor(y))
    else:
        w = _given_weights(weights, channels)
    model = eqx.tree_at(lambda m: m.weights, model, jnp.asarray(w))
    _refuse_if_unidentifiable(_linearised(model, x0)[0], names, "at the starting values")
    x, result, steps = _fit(model, x0)
    jac, r, pred = _linearised(model, x)
    if weights is None:  # each channel weighted by its own residual noise, then refitted
        # (a factor common to every channel, such as n/(n − p), changes neither the fit nor
        # its covariance, which is scaled by the residual variance)
        sigma = _channel_rms(np.asarray(pred) - y)
        w = 1.0 / np.maximum(sigma, _noise_floor(y))
        model = eqx.tree_at(lambda mm: mm.weights, model, jnp.asarray(w))
        x, result, steps2 = _fit(model, x)
        jac, r, pred = _linearised(model, x)
        steps = steps + steps2
    return _result(model, names, units, theta0, x, result, steps, jac, r, pred, y, throw,
                   channels, channel_units)


def _result(model, names, units, theta0, x, result, steps, jac, r, pred, y, throw,
            channels=WRENCH_NAMES, channel_units=WRENCH_UNITS):
    jac = np.asarray(jac)
    cond = _refuse_if_unidentifiable(jac, names, "at the solution")
    r = np.asarray(r)
    n, p = r.size, len(names)
    s2 = float(r @ r) / max(n - p, 1)
    cov_x = s2 * np.linalg.inv(jac.T @ jac)
    values = np.asarray(model.theta(x))
    d = np.where(model.positive, values, np.asarray(model.scale))  # dθ/dx
    cov = cov_x * np.outer(d, d)
    std = np.sqrt(np.diag(cov))
    with np.errstate(invalid="ignore", divide="ignore"):  # exact data: zero errors
        corr = cov / np.outer(std, std)
    corr = np.where(np.isfinite(corr), corr, 0.0)
    np.fill_diagonal(corr, 1.0)
    status = st.from_solver(result)
    pred = np.asarray(pred)
    out = Identification(
        names=names, values={k: float(v) for k, v in zip(names, values, strict=True)},
        std={k: float(v) for k, v in zip(names, std, strict=True)}, correlation=corr,
        covariance=cov,
        residual_rms={c: float(np.sqrt(np.mean((y[..., k] - pred[..., k]) ** 2)))
                      for k, c in enumerate(channels)},
        status=status, condition=cond,
        units=units,
        initial={k: float(v) for k, v in zip(names, theta0, strict=True)},
        n_data=int(y.size), steps=int(steps), predicted=pred, residuals=y - pred,
        channels=tuple(channels), channel_units=tuple(channel_units))
    if throw and not out.converged:
        raise st.ConvergenceError(f"identify did not converge: {st.describe(status)} after "
                                  f"{out.steps} steps", out)
    return out
