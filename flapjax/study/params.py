"""Design variables → the batch a study evaluates: control rows and, per point, the vehicle.

A design variable is a control input when ``vehicle.controls`` names it; any
other name is a physical parameter of the vehicle's preset, found through the
vehicle's own :class:`~flapjax.metadata.Origin` (the preset and parameters it
was built from; a vehicle changed since is refused, naming the preset call
that would build it).

* A preset with a traceable builder (:mod:`flapjax.vehicles.parameters`: every
  preset's, for its float parameters) gets the parameter columns themselves: the preset's
  ``check`` runs on them in NumPy, block by block (naming the first bad design
  point), and the traced function rebuilds each point's vehicle with the
  preset's ``build`` (:class:`Rebuild`), so a parameter study costs about what a
  control study costs.
* A parameter that is not a float (the split-cycle MAV's ``wing_mass=None``, the
  model's own) or a preset without a traceable builder: each distinct parameter row is built
  concretely (the preset checks its values) and the built vehicles' array
  leaves are stacked along the design axis; the traced function puts each
  point's row of leaves back (:func:`flapjax.study.compute.evaluate`).

Either way every array the override moves — inertia, hinge, strips, hinge
stiffness — is that point's, exactly as a vehicle built with that override.
Only values may vary: a parameter that changes the vehicle's structure (a
static field, a strip count, an array's shape, a compile-time number) is
refused, naming it.

Designs that vary only controls stack nothing: the vehicle stays one set of
arguments and the batch is the plain sweep path.
"""

from __future__ import annotations

import dataclasses
import hashlib

import jax
import numpy as np

from flapjax.vehicles import parameters as preset_parameters
from flapjax.vehicles import registry

_BUILD_CACHE_MAX = 4096

#: units of physical parameters by name (exact, then by suffix); controls carry their own
_UNITS = {"mass": "kg", "rho": "kg/m^3", "frequency": "Hz", "wing_area": "m^2", "r2_hat": "1",
          "pitch_axis": "1", "gravity": "m/s^2", "damping_ratio": "1"}
_SUFFIX_UNITS = (("_mass", "kg"), ("_length", "m"), ("_area", "m^2"), ("_deg", "deg"),
                 ("_density", "kg/m^3"), ("stiffness", "N*m/rad"), ("_frequency", "Hz"),
                 ("_radius", "m"), ("_hz", "Hz"))


def parameter_unit(name: str) -> str:
    """The SI unit of a preset parameter, from its name (``""`` where the name does not say)."""
    if name in _UNITS:
        return _UNITS[name]
    return next((u for s, u in _SUFFIX_UNITS if name.endswith(s)), "")


def _split(leaves):
    mask = tuple(isinstance(x, (jax.Array, np.ndarray)) for x in leaves)
    consts = tuple(x for x, a in zip(leaves, mask, strict=True) if not a)
    return mask, consts


def vehicle_fingerprint(vehicle) -> str:
    """Hash of a vehicle's structure, static fields and every array value."""
    leaves, treedef = jax.tree_util.tree_flatten(vehicle)
    h = hashlib.sha256(str(treedef).encode())
    for x in leaves:
        if isinstance(x, (jax.Array, np.ndarray)):
            a = np.asarray(x)
            h.update(repr((a.dtype.str, a.shape)).encode())
            h.update(np.ascontiguousarray(a).tobytes())
        else:
            h.update(repr(x).encode())
    return h.hexdigest()[:16]


@dataclasses.dataclass(frozen=True, eq=False)
class Variables:
    """How a design's columns reach the computation (see the module docstring)."""

    vehicle: object
    names: tuple[str, ...]
    control_cols: tuple[int, ...]  # design columns that are controls …
    control_index: tuple[int, ...]  # … and their index in the control vector
    param_cols: tuple[int, ...]
    preset: str | None = None
    base: dict = dataclasses.field(default_factory=dict)  # the vehicle's own overrides
    rebuild: Rebuild | None = None  # the preset's traceable builder, where it has one

    options: dict = dataclasses.field(default_factory=dict)  # the builder's structural options

    @property
    def param_names(self) -> tuple[str, ...]:
        return tuple(self.names[c] for c in self.param_cols)

    def units(self) -> dict:
        c = self.vehicle.controls
        out = {self.names[col]: c.units[j] for col, j in zip(self.control_cols, self.control_index,
                                                               strict=True)}
        out.update({n: parameter_unit(n) for n in self.param_names})
        return out

    def controls(self, points: np.ndarray) -> np.ndarray:
        """Full control rows ``(m, n)``: nominal, with the design's control columns set."""
        u = np.repeat(np.asarray(self.vehicle.controls.nominal, dtype=float)[None],
                      points.shape[0], axis=0)
        if self.control_cols:
            u[:, list(self.control_index)] = points[:, list(self.control_cols)]
        return u

    def check(self, rows: np.ndarray, first: int) -> None:
        """The preset's physical checks on parameter rows ``(m, k)``, naming the first bad point."""
        mod = preset_parameters.module(self.preset)
        try:
            mod.check({**self.base, **dict(zip(self.param_names, rows.T, strict=True))})
        except (ValueError, TypeError):
            for i, row in enumerate(rows):
                values = dict(zip(self.param_names, (float(x) for x in row), strict=True))
                try:
                    mod.check({**self.base, **values})
                except (ValueError, TypeError) as err:
                    raise ValueError(
                        f"design point {first + i}: {self.preset} with "
                        + ", ".join(f"{k}={v:g}" for k, v in values.items())
                        + f": {str(err).splitlines()[0]}") from None
            raise

    def build(self, row, where: str):
        """The vehicle at one parameter row (concrete, checked by its preset)."""
        values = dict(zip(self.param_names, (float(x) for x in row), strict=True))
        try:
            return registry.get(self.preset, **self.options, **self.base, **values)
        except (ValueError, TypeError) as err:
            raise ValueError(f"{where}: {self.preset} with "
                             + ", ".join(f"{k}={v:g}" for k, v in values.items())
                             + f": {str(err).splitlines()[0]}") from None

    def leaves(self, points: np.ndarray, first: int, cache: dict) -> tuple[np.ndarray, ...]:
        """Per point: the parameter columns ``((m, k),)`` (traceable preset, checked here) or
        the stacked array leaves ``(m, …)`` of its vehicle (``()`` if only controls vary)."""
        if not self.param_cols:
            return ()
        if self.rebuild is not None:
            rows = np.asarray(points[:, list(self.param_cols)], dtype=float)
            self.check(rows, first)
            return (rows,)
        base_leaves, base_def = jax.tree_util.tree_flatten(self.vehicle)
        base_mask, base_consts = _split(base_leaves)
        shapes = [np.shape(x) for x, a in zip(base_leaves, base_mask, strict=True) if a]
        rows = points[:, list(self.param_cols)]
        out = [np.empty((rows.shape[0], *s)) for s in shapes]
        for i, row in enumerate(rows):
            key = tuple(float(x) for x in row)
            arrays = cache.get(key)
            if arrays is None:
                v = self.build(row, f"design point {first + i}")
                leaves, treedef = jax.tree_util.tree_flatten(v)
                mask, consts = _split(leaves)
                arrays = [np.asarray(x, dtype=float) for x, a in zip(leaves, mask, strict=True)
                          if a]
                same = (treedef == base_def and mask == base_mask and consts == base_consts
                        and [a.shape for a in arrays] == shapes)
                if not same:
                    raise ValueError(
                        f"design point {first + i}: varying {', '.join(self.param_names)} changes "
                        f"the structure of {self.preset} (a static field, an array's shape or a "
                        "compile-time number), not only array values; a study varies array "
                        "values only (run one study per structure)")
                if len(cache) >= _BUILD_CACHE_MAX:
                    cache.clear()
                cache[key] = arrays
            for o, a in zip(out, arrays, strict=True):
                o[i] = a
        return tuple(out)


def resolve(vehicle, names) -> Variables:
    """Sort ``names`` into controls and preset parameters; check the vehicle can be rebuilt."""
    controls = vehicle.controls
    c_cols = tuple(k for k, n in enumerate(names) if n in controls.names)
    p_cols = tuple(k for k, n in enumerate(names) if n not in controls.names)
    c_index = tuple(controls.index(names[k]) for k in c_cols)
    if not p_cols:
        return Variables(vehicle, tuple(names), c_cols, c_index, ())
    unknown = ", ".join(names[k] for k in p_cols)
    origin = getattr(vehicle, "origin", None)
    if origin is None:
        raise ValueError(
            f"unknown design variable(s) {unknown}: not control inputs of {vehicle.name} "
            f"({', '.join(controls.names)}), and {vehicle.name} was not built by a registered "
            "preset whose parameters could be overridden")
    preset, base = registry.provenance(vehicle)
    defaults = preset_parameters.module(preset).DEFAULTS
    options = {k: v for k, v in origin.static if k not in defaults}
    clash = sorted(set(base) & {names[k] for k in p_cols})
    if clash:
        raise ValueError(f"design variable(s) {', '.join(clash)} also fixed by the vehicle's own "
                         f"overrides {base}; build the vehicle without them")
    rebuilt = registry.get(preset, **options, **base)
    if vehicle_fingerprint(rebuilt) != vehicle_fingerprint(vehicle):
        raise ValueError(
            f"the vehicle {vehicle.name!r} differs from flapjax.vehicle({preset!r}"
            + "".join(f", {k}={v!r}" for k, v in base.items())
            + "), so its parameters cannot be varied through the preset; build it with "
            "flapjax.vehicle(name, **overrides)")
    p_names = tuple(names[k] for k in p_cols)
    rebuild = None
    if preset_parameters.traceable(preset):
        structural = sorted(n for n in p_names if n in options)
        if structural:
            raise ValueError(
                f"varying {', '.join(structural)} changes the structure of {preset} (a static "
                "field, an array's shape or a compile-time number), not only array values; a "
                "study varies array values only (run one study per structure)")
        nonfloat = sorted(n for n in p_names if n in defaults and n not in origin.values)
        if not nonfloat:
            mod = preset_parameters.module(preset)
            mod.check({**base, **{n: np.asarray(defaults[n], dtype=float) for n in p_names
                                  if n in defaults}})  # names the unknown ones
            rebuild = Rebuild(preset, p_names, tuple(sorted(options.items())))
    return Variables(vehicle, tuple(names), c_cols, c_index, p_cols, preset, base, rebuild,
                     options)


@dataclasses.dataclass(frozen=True)
class Rebuild:
    """Each design point's vehicle from its parameter row, by the preset's traceable ``build``
    (the other parameters as the vehicle's origin holds them, traced leaves)."""

    preset: str
    names: tuple[str, ...]
    options: tuple = ()

    @property
    def solves(self) -> bool:
        """Whether the preset's build solves (the split-cycle MAV's trim for its hover
        frequency: ``build_solves`` in the preset module), so its rows map on one device."""
        mod = preset_parameters.module(self.preset)
        return bool(getattr(mod, "build_solves", lambda **_: False)(**dict(self.options)))

    def __call__(self, vehicle, row):
        mod = preset_parameters.module(self.preset)
        values = {**dict(vehicle.origin.static), **vehicle.origin.values}
        values = {k: v for k, v in values.items() if k in mod.DEFAULTS}
        values.update({n: row[j] for j, n in enumerate(self.names)})
        return mod.build(values, **dict(self.options))
