"""Designs of a study: full grids and space-filling random samples over named variables.

A :class:`Design` is a table of points, one row per point and one column per
named variable (SI).  A variable is either a control input of the vehicle
(``vehicle.controls.names``) or a physical parameter of its preset (a keyword
override of ``flapjax.vehicle(name, **overrides)``: ``mass``, ``wing_length``,
``hinge_stiffness`` …); :mod:`flapjax.study.params` tells them apart.

* :func:`grid` — the full tensor product of 1-D axes, points in C order (the
  last axis fastest); the result of a study keeps one dimension per axis.
* :func:`random_design` — ``n`` points by Latin hypercube (``"lhs"``: each
  variable's range cut into ``n`` equal strata, one point per stratum, strata
  paired at random) or independent uniform draws (``"uniform"``), seeded by an
  integer or a JAX PRNG key, so a design is reproducible from its seed.  Ranges: a control's
  published range (``ControlSpace.ranges``) unless ``ranges`` names it;
  physical parameters need an explicit ``ranges={name: (lo, hi)}``.

A design's :meth:`~Design.fingerprint` is a hash of its names, kind and point
values: a stored study refuses to resume with any other design.
"""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np

METHODS = ("lhs", "uniform")


@dataclasses.dataclass(frozen=True, eq=False)
class Design:
    """Points ``(size, len(names))`` in SI; ``axes`` the 1-D values of a grid (``None`` if random)."""

    names: tuple[str, ...]
    points: np.ndarray
    kind: str  # "grid", "lhs" or "uniform"
    axes: tuple[np.ndarray, ...] | None = None

    @property
    def size(self) -> int:
        return int(self.points.shape[0])

    @property
    def shape(self) -> tuple[int, ...]:
        """The result's shape over the design: one entry per grid axis, or ``(size,)``."""
        return tuple(len(a) for a in self.axes) if self.axes is not None else (self.size,)

    @property
    def dims(self) -> tuple[str, ...]:
        """The result's dimensions over the design: the grid axes' names, or ``("design",)``."""
        return self.names if self.axes is not None else ("design",)

    def column(self, name: str) -> np.ndarray:
        return self.points[:, self.names.index(name)]

    def fingerprint(self) -> str:
        h = hashlib.sha256(repr((self.kind, self.names, self.points.shape)).encode())
        h.update(np.ascontiguousarray(self.points, dtype="<f8"))  # its buffer: no copy
        return h.hexdigest()[:16]

    def describe(self) -> str:
        if self.axes is not None:
            return "grid " + " x ".join(f"{n}[{len(a)}]" for n, a in zip(self.names, self.axes,
                                                                        strict=True))
        return f"{self.kind} design of {self.size} points over {', '.join(self.names)}"


def _axis(name: str, values) -> np.ndarray:
    try:
        out = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"grid axis {name} must be numbers (SI), got {values!r}") from None
    if out.ndim != 1:
        raise ValueError(f"grid axis {name} must be 1-D, one value per point, got shape {out.shape}")
    if out.size == 0:
        raise ValueError(f"grid axis {name} is empty: give at least one value (SI)")
    bad = np.flatnonzero(~np.isfinite(out))
    if bad.size:
        raise ValueError(f"grid axis {name} must be finite, got {name}[{bad[0]}] = {out[bad[0]]}")
    if np.unique(out).size != out.size:
        raise ValueError(f"grid axis {name} repeats a value: {out.tolist()}")
    return out


def grid(**axes) -> Design:
    """The full grid over ``axes`` (name → 1-D values, SI), e.g. ``grid(phi_amp=…, alpha0=…)``."""
    if not axes:
        raise ValueError("grid needs at least one axis, e.g. grid(phi_amp=np.linspace(0.8, 1.2, 5))")
    names = tuple(axes)
    values = tuple(_axis(n, v) for n, v in axes.items())
    mesh = np.meshgrid(*values, indexing="ij")
    points = np.stack([m.reshape(-1) for m in mesh], axis=1)
    return Design(names=names, points=points, kind="grid", axes=values)


def parse_axis(text: str) -> tuple[str, np.ndarray]:
    """``"NAME=START:STOP:COUNT"`` (SI) → ``(name, linspace)``; ``ValueError`` naming the part."""
    name, sep, spec = text.partition("=")
    parts = spec.split(":")
    if not sep or not name or len(parts) != 3:
        raise ValueError(f"grid axis {text!r} must read NAME=START:STOP:COUNT")
    try:
        start, stop = float(parts[0]), float(parts[1])
        count = int(parts[2])
    except ValueError:
        raise ValueError(f"grid axis {text!r}: START and STOP must be numbers and COUNT an "
                         "integer") from None
    if count <= 0:
        raise ValueError(f"grid axis {name}: COUNT must be a positive integer, got {count}")
    if count > 1 and start == stop:
        raise ValueError(f"grid axis {name}: START = STOP = {start:g} with COUNT {count} repeats "
                         "one value")
    return name, np.linspace(start, stop, count)


def _rng(key) -> np.random.Generator:
    """A NumPy generator seeded by an integer or by a JAX PRNG key's data (no JAX arrays of size n)."""
    if isinstance(key, (int, np.integer)) and not isinstance(key, bool):
        if key < 0:
            raise ValueError(f"seed must be a non-negative integer, got {key}")
        return np.random.default_rng(int(key))
    try:
        import jax

        data = np.asarray(jax.random.key_data(key) if jax.dtypes.issubdtype(
            key.dtype, jax.dtypes.prng_key) else key, dtype=np.uint32)
    except (AttributeError, TypeError, ValueError):
        raise ValueError(f"key must be a JAX PRNG key or a non-negative integer, got {key!r}") \
            from None
    return np.random.default_rng(data.ravel().tolist())


def _unit_samples(key, n: int, d: int, method: str) -> np.ndarray:
    """``(n, d)`` points in the unit cube: Latin hypercube or independent uniform.

    Drawn by NumPy (seeded from ``key``), column by column: a 10⁶-point design
    holds its ``(n, d)`` table and one permutation, nothing more.
    """
    rng = _rng(key)
    u = rng.random((n, d))
    if method == "lhs":
        for j in range(d):
            u[:, j] += rng.permutation(n)
            u[:, j] /= n
    return u


def check_range(name: str, lo_hi) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in lo_hi)
    except (TypeError, ValueError):
        raise ValueError(f"range of {name} must be a pair (lo, hi) of numbers (SI), "
                         f"got {lo_hi!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise ValueError(f"range of {name} must be finite with lo < hi, got ({lo!r}, {hi!r})")
    return lo, hi


def random_design(vehicle, n: int, *, names, key=0, method: str = "lhs", ranges=None) -> Design:
    """``n`` random points over ``names`` (controls and/or preset parameters), SI.

    ``key``: a JAX PRNG key or a non-negative integer seed (the draws are NumPy's,
    seeded from it); ``method``: ``"lhs"`` or
    ``"uniform"``; ``ranges``: ``{name: (lo, hi)}``, required for physical
    parameters, optional for controls (default: the published range
    ``vehicle.controls.ranges``).  A control's range must lie inside its hard
    limits.  Parameter names are checked when the study builds the vehicle.
    """
    if isinstance(n, bool) or int(n) != n or int(n) <= 0:
        raise ValueError(f"random design size n must be a positive integer, got {n!r}")
    if method not in METHODS:
        raise ValueError(f"unknown design method {method!r}; use one of {', '.join(METHODS)}")
    names = (names,) if isinstance(names, str) else tuple(names)
    if not names:
        raise ValueError("random_design needs at least one name")
    if len(set(names)) != len(names):
        raise ValueError(f"random_design names a variable twice: {names}")
    ranges = dict(ranges or {})
    extra = set(ranges) - set(names)
    if extra:
        raise ValueError(f"ranges given for {sorted(extra)}, which are not among names {names}")
    bounds = np.array([_bounds(vehicle, name, ranges.get(name)) for name in names])
    points = _unit_samples(key, int(n), len(names), method)
    points *= bounds[:, 1] - bounds[:, 0]  # in place: no (n, d) temporaries
    points += bounds[:, 0]
    return Design(names=names, points=points, kind=method)


def _bounds(vehicle, name, given):
    controls = vehicle.controls
    if name not in controls.names:
        if given is None:
            raise ValueError(f"{name} is not a control input of {vehicle.name}; a physical "
                             f"parameter needs ranges={{{name!r}: (lo, hi)}} (SI)")
        return check_range(name, given)
    j = controls.index(name)
    if given is None:
        return tuple(float(x) for x in np.asarray(controls.ranges)[j])
    lo, hi = check_range(name, given)
    lim_lo, lim_hi = (float(x) for x in np.asarray(controls.limits)[j])
    if not (lim_lo < lo and hi < lim_hi):
        raise ValueError(f"range of {name} ({lo:g}, {hi:g}) must lie inside its limits "
                         f"({lim_lo:g}, {lim_hi:g}) {controls.units[j]}")
    return lo, hi
