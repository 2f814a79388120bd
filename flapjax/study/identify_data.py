"""The data :func:`flapjax.identify` fits: layouts, checks, readers and writers.

Three kinds of data, each an :class:`xarray.Dataset`:

*Cycle-averaged force tables* (the layout :func:`flapjax.study` writes for
``analysis="wrench"`` on a random design): a dimension ``design``; one
coordinate along it per control input that varies (named as
``vehicle.controls`` names them, ``units`` in its attrs, the vehicle's SI unit;
inputs not given are held nominal); the six channels ``Fx Fy Fz`` (``units``
``N``) and ``Mx My Mz`` (``N*m``), body axes about the CoM.  A grid study's
dataset is accepted too (its grid dimensions are stacked into ``design``).

*Tethered force time series* over whole wingbeats: the same, with a second
dimension ``phase`` (its coordinate the wingbeat phase in cycles, ``units``
``"1"``, one grid for every design) and the six channels over
``(design, phase)``; what a force sensor records once the transients have died
(:func:`series_dataset` writes one from a model).  A series sampled in time is
given on ``phase = t f``.

:func:`load_forces` reads a zarr store, a netCDF file or a CSV with columns
``name[unit]`` (a series: one row per sample, with a ``phase[1]`` column; rows
with equal controls form one design).

*Free-flight trajectories* (motion capture): a dimension ``time`` (its
coordinate in ``s``, uniformly spaced), the pose channels ``x y z`` (``m``, the
CoM in the world frame) and ``yaw pitch roll`` (``rad``, ZYX angles of the body
in the world frame, :func:`flapjax.frames.rotmat_to_euler_zyx`), and either the
controls as data variables along ``time`` (each held from its sample to the
next: :class:`~flapjax.control.base.Schedule`; controls not given stay nominal)
or ``controller=`` (the law that flew it).  The flight starts at the first
sample's pose, at rest, with every actuator on its steady state (the state
:func:`flapjax.initial_state` gives, moved there), unless ``data.attrs["y0"]``
gives the whole state.  The model is :func:`flapjax.fly` of the rebuilt vehicle, one control interval
per sample (forward-mode adjoint, so the fit's Jacobian is ``jax.jacfwd`` through
the flight); a CSV with a ``time[s]`` column is read as a trajectory.
"""

from __future__ import annotations

from pathlib import Path

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax.analysis.averaging import tethered_wrench_series
from flapjax.analysis.effectiveness import WRENCH_NAMES, WRENCH_UNITS
from flapjax.control.base import Schedule

FLIGHT_NAMES = ("x", "y", "z", "yaw", "pitch", "roll")
FLIGHT_UNITS = ("m",) * 3 + ("rad",) * 3
_UNIT_ALIASES = {"N*m": {"N*m", "N m", "Nm", "N·m"}, "N": {"N"}}


def _as_design(data):
    dims = [d for d in data.dims if d not in ("output", "input")]
    if "design" in data.dims:
        return data
    if not dims:
        raise ValueError("data has no design dimension (a dataset with a 'design' dimension, "
                         "or the grid dimensions of a study)")
    return data.stack(design=dims).reset_index("design")


def phases_of(data):
    """The series' wingbeat phases (cycles; NumPy), or ``None`` for a force table."""
    if "phase" not in data.dims:
        return None
    got = str(data["phase"].attrs.get("units", "1")) if "phase" in data.coords else None
    if got is None:
        raise ValueError("data has a phase dimension but no phase coordinate (the wingbeat "
                         "phase of each sample, in cycles)")
    if got not in ("1", "cycles", ""):
        raise ValueError(f"data coordinate phase: units {got!r}, expected '1' (cycles)")
    phase = np.asarray(data["phase"].values, dtype=float)
    if phase.size == 0 or not np.all(np.isfinite(phase)):
        raise ValueError(f"data coordinate phase: not a grid of finite phases: {phase}")
    return phase


def read_data(vehicle, data):
    """``(controls (m, n), forces (m, 6) or a series (m, n_phase, 6))`` from ``data``,
    checked (NumPy); a trajectory: ``(controls (n, n_u) or None, poses (n, 6))``."""
    if "time" in data.dims:
        return read_flight(vehicle, data)
    phase = phases_of(data)
    if phase is not None:
        data = data.transpose("design", "phase", ...) if "design" in data.dims else data
    data = _as_design(data) if phase is None else data
    if "design" not in data.dims:
        raise ValueError("data has no design dimension (a dataset with a 'design' dimension)")
    expected = ("design",) if phase is None else ("design", "phase")
    y = _checked_channels(data, WRENCH_NAMES, WRENCH_UNITS, expected)
    u = _control_table(vehicle, data, [n for n in data.coords if n in vehicle.controls.names],
                       "coordinate", "design")
    return u, y


def _control_table(vehicle, data, names, kind, dim):
    """Controls ``(n, n_u)`` along ``dim``: the variables ``names`` of ``data`` (a control's
    name, the vehicle's SI unit), the others nominal; checked against the vehicle's limits."""
    c = vehicle.controls
    u = np.repeat(np.asarray(c.nominal, dtype=float)[None], data.sizes[dim], axis=0)
    for name in names:
        got, want = str(data[name].attrs.get("units", "")), c.units[c.index(name)]
        if got != want:
            raise ValueError(f"data {kind} {name}: units {got!r}, expected {want!r} "
                             f"(the vehicle's SI unit)")
        col = np.asarray(data[name].values, dtype=float)
        bad = np.flatnonzero(~np.isfinite(col))
        if bad.size:
            raise ValueError(f"data {kind} {name}: NaN at {dim} index {bad[0]}")
        u[:, c.index(name)] = col
    vehicle.check_controls(u, "of the data")
    return u


def _checked_channels(data, names, units, dims):
    """The channels ``names`` of ``data`` stacked on a last axis, units and NaNs checked."""
    missing = [c for c in names if c not in data.data_vars]
    if missing:
        raise ValueError(f"data has no channel(s) {', '.join(missing)} (needs "
                         f"{', '.join(names)}, units {', '.join(sorted(set(units)))})")
    for name, unit in zip(names, units, strict=True):
        got = str(data[name].attrs.get("units", ""))
        if got not in _UNIT_ALIASES.get(unit, {unit}):
            raise ValueError(f"data variable {name}: units {got!r}, expected {unit!r}")
        if data[name].dims != dims:
            raise ValueError(f"data variable {name}: dimensions {data[name].dims}, expected "
                             f"{dims}")
        v = np.asarray(data[name].values, dtype=float)
        bad = np.flatnonzero(~np.all(np.isfinite(v.reshape(v.shape[0], -1)), axis=1))
        if bad.size:
            raise ValueError(f"data variable {name}: {int(np.sum(~np.isfinite(v)))} NaN or "
                             f"infinite sample(s), the first at {dims[0]} index {bad[0]}; drop "
                             f"them (ds.dropna({dims[0]!r}))")
    return np.stack([np.asarray(data[n].values, dtype=float) for n in names], axis=-1)


def read_flight(vehicle, data):
    """``(controls (n, n_u) or None, poses (n, 6))`` of a trajectory (module docstring)."""
    if "time" not in data.coords:
        raise ValueError("data has a time dimension but no time coordinate (s)")
    got = str(data["time"].attrs.get("units", ""))
    if got != "s":
        raise ValueError(f"data coordinate time: units {got!r}, expected 's'")
    t = np.asarray(data["time"].values, dtype=float)
    if t.size < 2 or not np.all(np.isfinite(t)):
        raise ValueError(f"data coordinate time: needs ≥ 2 finite sample times, got {t}")
    dt = np.diff(t)
    if not (np.all(dt > 0) and np.allclose(dt, dt[0], rtol=1e-9, atol=0)):
        raise ValueError(f"data coordinate time: samples must be uniformly spaced and "
                         f"increasing (spacing from {dt.min():.6g} to {dt.max():.6g} s)")
    y = _checked_channels(data, FLIGHT_NAMES, FLIGHT_UNITS, ("time",))
    given = [n for n in vehicle.controls.names if n in data.data_vars]
    if not given:
        return None, y
    return _control_table(vehicle, data, given, "variable", "time"), y


def load_forces(path):
    """A force table: a zarr store (as ``flapjax.study(out=…)`` writes), a netCDF file, or a CSV
    with one column per control and ``Fx … Mz``, each headed ``name[unit]``."""
    import xarray as xr

    path = Path(path)
    if path.suffix.lower() == ".csv":
        return _load_csv(path)
    if path.suffix.lower() in (".nc", ".netcdf"):
        return xr.load_dataset(path)
    return xr.open_zarr(path).load()


def _load_csv(path: Path):
    import xarray as xr

    with path.open() as f:
        header = f.readline().strip().split(",")
    values = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if values.shape[1] != len(header):
        raise ValueError(f"{path}: {values.shape[1]} columns but {len(header)} header fields")
    cols = {}
    for k, field in enumerate(header):
        name, _, unit = field.strip().partition("[")
        if not unit.endswith("]"):
            raise ValueError(f"{path}: column {field!r} has no unit (write it as name[unit])")
        cols[name.strip()] = (values[:, k], unit[:-1].strip())
    if "phase" in cols:
        return _series_from_rows(path, cols)
    if "time" in cols:
        t, unit = cols.pop("time")
        return xr.Dataset({n: ("time", v, {"units": u}) for n, (v, u) in cols.items()},
                          coords={"time": ("time", t, {"units": unit})})
    data = {n: ("design", v, {"units": u}) for n, (v, u) in cols.items() if n in WRENCH_NAMES}
    coords = {n: ("design", v, {"units": u}) for n, (v, u) in cols.items()
              if n not in WRENCH_NAMES}
    return xr.Dataset(data, coords=coords)


def _series_from_rows(path, cols):
    """A series from one CSV row per sample: rows with equal controls are one design, and
    every design has the same phase grid."""
    import xarray as xr

    controls = [n for n in cols if n not in WRENCH_NAMES and n != "phase"]
    phase = cols["phase"][0]
    keys = (np.stack([cols[n][0] for n in controls], axis=1) if controls
            else np.zeros((phase.size, 0)))
    rows, design = np.unique(keys, axis=0, return_inverse=True)
    design = design.ravel()
    grid = np.unique(phase)
    if not np.all(np.bincount(design, minlength=len(rows)) == grid.size) or \
            len(set(zip(design.tolist(), phase.tolist(), strict=True))) != phase.size:
        raise ValueError(f"{path}: every set of control values needs one row at each of the "
                         f"{grid.size} phases of the series")
    at = np.searchsorted(grid, phase)
    data = {}
    for n in WRENCH_NAMES:
        if n in cols:
            v = np.full((len(rows), grid.size), np.nan)
            v[design, at] = cols[n][0]
            data[n] = (("design", "phase"), v, {"units": cols[n][1]})
    coords = {n: ("design", rows[:, k], {"units": cols[n][1]}) for k, n in enumerate(controls)}
    coords["phase"] = ("phase", grid, {"units": cols["phase"][1]})
    return xr.Dataset(data, coords=coords)


def series_dataset(vehicle, u, phase):
    """The tethered force series of ``vehicle`` at each design point of ``u`` on the wingbeat
    ``phase`` grid (cycles), in the layout :func:`identify` reads (module docstring):
    synthetic data, or a model's prediction to set beside a measurement.

    ``u``: a :class:`~flapjax.study.design.Design` over control inputs (those it does not
    name are held nominal), or a table ``(m, n)`` of every control."""
    import xarray as xr

    c = vehicle.controls
    if hasattr(u, "points") and hasattr(u, "names"):
        other = [n for n in u.names if n not in c.names]
        if other:
            raise ValueError(f"series_dataset: {', '.join(other)} not control inputs of "
                             f"{vehicle.name} ({', '.join(c.names)})")
        table_ = np.repeat(np.asarray(c.nominal, dtype=float)[None], u.size, axis=0)
        for name in u.names:
            table_[:, c.index(name)] = u.column(name)
        u = table_
    u = vehicle.check_controls(np.atleast_2d(np.asarray(u, dtype=float)), "of the series")
    phase = np.asarray(phase, dtype=float).ravel()
    w = np.stack([np.asarray(tethered_wrench_series(vehicle, row, phase)) for row in u])
    data = {n: (("design", "phase"), w[..., k], {"units": unit})
            for k, (n, unit) in enumerate(zip(WRENCH_NAMES, WRENCH_UNITS, strict=True))}
    coords = {n: ("design", u[:, k], {"units": c.units[k]}) for k, n in enumerate(c.names)}
    coords["phase"] = ("phase", phase, {"units": "1"})
    return xr.Dataset(data, coords=coords, attrs={"vehicle": vehicle.name, "analysis": "series"})


def trajectory_dataset(vehicle, flight, *, controls: bool = True):
    """A flown :class:`~flapjax.flight.Flight` (one saved state per control interval:
    ``fly(..., saves=1)``) as a trajectory in the layout :func:`identify` reads (module
    docstring): the poses at each sample and, with ``controls``, the controls held from
    each sample to the next."""
    import xarray as xr

    from flapjax.frames import quat_to_rotmat, rotmat_to_euler_zyx

    t = np.asarray(flight.t, dtype=float)
    y = np.asarray(flight.y, dtype=float)
    if t.size < 2 or not np.allclose(np.diff(t), t[1] - t[0], rtol=1e-9, atol=0) or \
            y.shape[0] != t.size:
        raise ValueError("trajectory_dataset: the flight needs one saved state per control "
                         "interval (fly(..., saves=1)) on a uniform grid")
    angles = np.asarray(jax.vmap(lambda q: rotmat_to_euler_zyx(quat_to_rotmat(q)))(
        jnp.asarray(y[:, 3:7])))
    pose = np.concatenate([y[:, 0:3], angles], axis=1)
    data = {n: ("time", pose[:, k], {"units": u})
            for k, (n, u) in enumerate(zip(FLIGHT_NAMES, FLIGHT_UNITS, strict=True))}
    if controls:
        u = np.asarray(flight.u, dtype=float)
        held = np.concatenate([u[1:], u[-1:]])  # u[k + 1]: the interval that starts at t[k]
        c = vehicle.controls
        data.update({n: ("time", held[:, k], {"units": c.units[k]})
                     for k, n in enumerate(c.names)})
    return xr.Dataset(data, coords={"time": ("time", t, {"units": "s"})},
                      attrs={"vehicle": vehicle.name, "analysis": "trajectory"})


class FlightRecord(eqx.Module):
    """How a trajectory was flown: its sample times, the law (a control schedule or the
    controller), the first pose or the whole start state."""

    t0: float = eqx.field(static=True)
    dt: float = eqx.field(static=True)
    n: int = eqx.field(static=True)
    controller: object
    pose0: jnp.ndarray  # (6,) x y z yaw pitch roll at t0
    y0: jnp.ndarray | None = None
    steps: int | None = eqx.field(static=True, default=None)  # equal steps per sample (None: adaptive)

    def start(self, vehicle):
        """``y0``, else at rest at the first pose, every actuator and hinge on its tethered
        steady state at the first controls (the state :func:`flapjax.initial_state` gives,
        moved to that pose); traceable in the vehicle."""
        from flapjax.analysis.steady_state import periodic_steady_state
        from flapjax.dynamics import rigid_body as rb
        from flapjax.frames import euler_zyx_to_quat

        if self.y0 is not None:
            return self.y0
        u0 = (self.controller.u[0] if isinstance(self.controller, Schedule)
              else getattr(self.controller, "u_trim", vehicle.controls.nominal))
        if self.t0 != 0.0 and vehicle.has_states:
            raise ValueError("a trajectory of a vehicle with states that starts at t ≠ 0 needs "
                             "its whole start state: data.attrs['y0']")
        z = (periodic_steady_state(vehicle, u0).z0 if vehicle.has_states else jnp.zeros(0))
        q = euler_zyx_to_quat(self.pose0[3], self.pose0[4], self.pose0[5])
        return jnp.concatenate([rb.rigid_state(self.pose0[:3], q), z])

    def poses(self, vehicle):
        """Poses ``(n − 1, 6)`` at the samples after the first."""
        from flapjax.flight import fly
        from flapjax.frames import quat_to_rotmat, rotmat_to_euler_zyx

        f = fly(vehicle, self.controller, self.start(vehicle), self.t0 + (self.n - 1) * self.dt,
                t0=self.t0, control_dt=self.dt, saves=1, adjoint=diffrax.ForwardMode(),
                steps=self.steps, throw=False)
        ys = f.y[1:]
        angles = jax.vmap(lambda q: rotmat_to_euler_zyx(quat_to_rotmat(q / jnp.linalg.norm(q))))(
            ys[:, 3:7])
        return jnp.concatenate([ys[:, 0:3], angles], axis=1)


def flight_record(vehicle, data, u, y, controller, steps=None):
    """The :class:`FlightRecord` of a trajectory (``steps``: equal solver steps per sample
    interval, else adaptive)."""
    if steps is not None and not (isinstance(steps, int) and steps > 0):
        raise ValueError(f"flight_steps must be a positive integer or None, got {steps!r}")
    t = np.asarray(data["time"].values, dtype=float)
    if controller is None:
        if u is None:
            raise ValueError("a trajectory needs its controls (data variables named as the "
                             f"vehicle's: {', '.join(vehicle.controls.names)}) or controller=")
        controller = Schedule(jnp.asarray(u))
    elif u is not None:
        raise ValueError("give a trajectory's controls or controller=, not both")
    y0 = data.attrs.get("y0")
    y0 = None if y0 is None else jnp.asarray(np.asarray(y0, dtype=float))
    return FlightRecord(float(t[0]), float(t[1] - t[0]), int(t.size), controller, jnp.asarray(y[0]),
                        y0, steps)
