"""Batched evaluation of cycle averages over grids of controls.

:func:`sweep_batch` evaluates ``f(u)`` for every row of a ``(m, n)`` control
array with ``jax.lax.map(..., batch_size=chunk)``: each chunk is vectorised by
``vmap`` and only one chunk's intermediates are alive at a time, so memory is
bounded whatever ``m`` (measured: a plain ``vmap`` of 10⁴ blade-element
Jacobians asked XLA for 17 GB; chunks of a few hundred stay well under 1 GB).
On CPU the default chunk is a single row, the fastest there.
With several devices (by default every local device: on CPU flapjax asks XLA
for one per core, :mod:`flapjax.config`) the rows are split across them by
``jax.shard_map`` and each device maps its own share in chunks.  :func:`sweep` is the one-input
version along a named input with the others at nominal.
"""

from __future__ import annotations

import jax
import numpy as np
from jax.sharding import PartitionSpec

from flapjax.analysis import dispatch
from flapjax.analysis.averaging import DEFAULT_SAMPLES, _opt, averaged_wrench, resolved_method
from flapjax.analysis.effectiveness import control_effectiveness


def _wrench_fn(vehicle, n_samples, method, v_b=None):
    return lambda u: averaged_wrench(vehicle, u, n_samples, velocity_b=v_b, method=method)


def _effectiveness_fn(vehicle, n_samples, method, v_b=None):
    return lambda u: control_effectiveness(vehicle, u, n_samples, velocity_b=v_b,
                                           method=method).matrix


_MAKERS = {"wrench": _wrench_fn, "effectiveness": _effectiveness_fn}


def map_sharded(fn, xs, chunk: int, devices=(), axis: str = "batch"):
    """``fn`` of every row of the pytree ``xs`` (leading axis), ``chunk`` rows per vectorised step.

    With several ``devices`` the rows are split over a one-axis
    :class:`jax.sharding.Mesh` named ``axis`` by ``jax.shard_map`` (the row count
    must be a multiple of the device count) and each device maps its share, with no
    communication between them.  (optimistix's and lineax's solves do not run under
    ``shard_map``, so rows that solve — a trim, a vehicle with states — are mapped on one
    device: :func:`~flapjax.analysis.dispatch.batch_devices`.)
    """
    if len(devices) < 2:
        return jax.lax.map(fn, xs, batch_size=chunk)
    mesh = jax.make_mesh((len(devices),), (axis,), devices=devices,
                         axis_types=(jax.sharding.AxisType.Auto,))
    return jax.shard_map(
        lambda x: jax.lax.map(fn, x, batch_size=chunk),
        mesh=mesh, in_specs=PartitionSpec(axis), out_specs=PartitionSpec(axis),
        check_vma=False,  # rows are independent: no collective, nothing to check
    )(xs)


def _map_rows(vehicle, us, v_b, quantity, n_samples, method, chunk, devices):
    """``quantity`` of every row of ``us`` in chunks; over ``devices`` when there are several."""
    return map_sharded(_MAKERS[quantity](vehicle, n_samples, method, v_b), us, chunk, devices)


def check_grid(vehicle, us, name: str = "us") -> np.ndarray:
    """Validate a concrete ``(m, n)`` control grid (argument ``name``), naming the first bad row."""
    try:
        us = np.asarray(us, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"control grid {name} must be an array of numbers (SI), got {us!r}") from None
    n = vehicle.controls.size
    if us.ndim != 2 or us.shape[1] != n:  # a single vector would pass check_controls
        raise ValueError(
            f"control grid {name} must have shape (m, {n}): one row of the {n} inputs per "
            f"point, got shape {us.shape}"
        )
    if us.shape[0] == 0:
        raise ValueError(
            f"control grid {name} is empty (shape {us.shape}); it must have shape (m, {n}) "
            "with at least one row"
        )
    return vehicle.check_controls(us, name)


#: grids of up to this many rows are padded (repeating the last row) to a power of two, at least 16
SMALL_GRID = 64


def padded_rows(m: int) -> int:
    """Rows a grid of ``m`` is evaluated on: a small grid rounds up to 16, 32 or 64 rows, so
    that sweeps of similar lengths share one compiled program instead of compiling one per
    length (each row is computed on its own; the padding only costs its run time)."""
    return max(16, 1 << (m - 1).bit_length()) if m <= SMALL_GRID else m


def sweep_batch(
    vehicle, us, n_samples: int = DEFAULT_SAMPLES, *, chunk: int | None = None,
    quantity: str = "wrench", method: str = "auto", devices=None, progress=None, velocity_b=None,
):
    """``quantity`` ("wrench" → (m, 6), "effectiveness" → (m, 6, n)) for each control row.

    ``chunk``: rows per vectorised step (default
    :func:`~flapjax.analysis.dispatch.default_chunk`: 1 on CPU, 256 on accelerators).
    ``devices``: the JAX devices to shard the rows over (default
    :func:`~flapjax.analysis.dispatch.batch_devices`: all local devices, one per
    core on CPU, for a vehicle without states; ``()`` for one device).
    ``progress``: optional callable ``progress(done, total)``; the grid is then
    evaluated in blocks so the caller can report.
    ``velocity_b``: the body's steady velocity (m/s, B; default at rest), e.g. the
    preset's :attr:`~flapjax.vehicle.Vehicle.reference_velocity_b`.
    """
    us = check_grid(vehicle, us)
    if quantity not in _MAKERS:
        raise ValueError(f"unknown sweep quantity {quantity!r}; use one of {', '.join(_MAKERS)}")
    chunk = dispatch.default_chunk() if chunk is None else int(chunk)
    if chunk < 1:
        raise ValueError(f"chunk must be ≥ 1, got {chunk}")
    devices = dispatch.batch_devices(vehicle, devices)
    n_dev = max(len(devices), 1)
    block = us.shape[0] if progress is None else chunk * n_dev * 16
    out = []
    for start in range(0, us.shape[0], block):
        part = us[start:start + block]
        rows = padded_rows(part.shape[0])
        pad = rows - part.shape[0] + (-rows) % (n_dev * min(chunk, rows))
        padded = np.concatenate([part, np.repeat(part[-1:], pad, axis=0)]) if pad else part
        per_device = min(chunk, padded.shape[0] // n_dev)
        v_b = _opt(velocity_b)
        res = dispatch.call(_map_rows, vehicle, padded, v_b,
                            static=(quantity, int(n_samples), resolved_method(vehicle, method),
                                    per_device, devices))
        out.append(np.asarray(res)[: part.shape[0]])
        if progress is not None:
            progress(min(start + block, us.shape[0]), us.shape[0])
    return np.concatenate(out, axis=0)


def check_values(name: str, values) -> np.ndarray:
    """Validate the concrete sweep ``values`` of input ``name``: a non-empty, finite 1-D array."""
    try:
        out = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"values for input {name} must be numbers (SI), got {values!r}") from None
    if out.ndim > 1:
        raise ValueError(
            f"values for input {name} must be a 1-D array, one value per point, "
            f"got shape {out.shape}"
        )
    out = np.atleast_1d(out)
    if out.size == 0:
        raise ValueError(f"values for input {name} is empty: give at least one value (SI)")
    bad = np.flatnonzero(~np.isfinite(out))
    if bad.size:
        raise ValueError(f"values for input {name} must be finite, got values[{bad[0]}] = "
                         f"{out[bad[0]]}")
    return out


def one_at_a_time(vehicle, name: str, values, u0=None) -> np.ndarray:
    """Control grid varying input ``name`` over ``values`` (SI), others at ``u0``/nominal."""
    j = vehicle.controls.index(name)
    values = check_values(name, values)
    base = np.asarray(vehicle.controls.nominal if u0 is None else u0, dtype=float)
    if base.shape != (vehicle.controls.size,):
        raise ValueError(f"u0 must have shape ({vehicle.controls.size},), got {base.shape}")
    grid = np.repeat(base[None, :], values.shape[0], axis=0)
    grid[:, j] = values
    return grid


def sweep(vehicle, name: str, values, n_samples: int = DEFAULT_SAMPLES, **kwargs) -> np.ndarray:
    """Averaged wrench (len(values), 6) as input ``name`` takes ``values`` (SI)."""
    return sweep_batch(vehicle, one_at_a_time(vehicle, name, values), n_samples, **kwargs)


def default_values(vehicle, name: str, step_deg: float = 5.0) -> np.ndarray:
    """The published sweep range of ``name`` in steps (5° for angles)."""
    lo, hi = np.asarray(vehicle.controls.ranges[vehicle.controls.index(name)])
    unit = vehicle.controls.units[vehicle.controls.index(name)]
    step = np.deg2rad(step_deg) if unit == "rad" else (hi - lo) / 10.0
    n = int(round((hi - lo) / step)) + 1
    return np.linspace(lo, hi, n)
