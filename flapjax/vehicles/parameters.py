"""A preset's physical parameters: values, units and provenance; the traceable builders.

Every preset module (the module its registry builder names) declares

``DEFAULTS``
    the overridable parameters and their default values (SI, degrees or grams
    where the name says so);
``PARAMETERS``
    ``name → (unit, provenance, source)``: ``provenance`` is ``"published"``
    (``source``: where from) or ``"chosen"`` (``source``: the reason);

and a *traceable* preset also

``build(values, **options) -> Vehicle``
    pure ``jax.numpy`` of the float parameters in ``values`` (a dict with every
    key of ``DEFAULTS``), structure (strip counts, which parts exist) fixed by
    ``options``, so ``jax.vmap(build)`` over stacked values is a batch of
    vehicles and ``jax.jacfwd`` reaches every parameter;
``check(values)``
    the physical checks (positive mass, ranges), in NumPy on concrete values,
    scalars or arrays of them, raising the preset's one-line ``ValueError``
    naming the parameter and the first bad value.  ``build`` does not check.

Every vehicle a preset builds carries its :class:`~flapjax.metadata.Origin`
(preset, parameter values, options); :func:`parameters`
reads it, the study (:mod:`flapjax.study.params`) and
:func:`flapjax.identify` rebuild through it.
"""

from __future__ import annotations

import dataclasses
import importlib
import numbers

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax.geometry.mass import xp
from flapjax.geometry.planform import concrete
from flapjax.metadata import Origin
from flapjax.vehicle import as_array
from flapjax.vehicles import registry

PROVENANCES = ("published", "chosen")


@dataclasses.dataclass(frozen=True)
class Parameter:
    """One overridable physical parameter of a preset, as a vehicle was built with it."""

    name: str
    value: object  # float (or an array for a batch of vehicles; a switch or tuple as given)
    unit: str
    provenance: str  # "published" or "chosen"
    source: str  # the publication, or why the value was chosen
    default: object

    @property
    def overridden(self) -> bool:
        return not _same(self.value, self.default)

    def as_dict(self) -> dict:
        value = self.value
        if isinstance(value, np.ndarray | jnp.ndarray):
            value = np.asarray(value).tolist()
        return {"name": self.name, "value": value, "unit": self.unit,
                "provenance": self.provenance, "source": self.source,
                "default": self.default, "overridden": self.overridden}


def _same(a, b) -> bool:
    if isinstance(a, bool | str | tuple | type(None)) or isinstance(b, bool | str | tuple | type(None)):
        return a == b
    return bool(np.all(np.asarray(a, dtype=float) == np.asarray(b, dtype=float)))


def is_number(x) -> bool:
    """A float parameter (traced as an array leaf), not a switch, ``None`` or a tuple."""
    if isinstance(x, bool | np.bool_):
        return False
    return isinstance(x, numbers.Number | np.ndarray | jnp.ndarray)


def module(preset: str):
    """The module that defines preset ``preset``'s builder (``DEFAULTS``, ``PARAMETERS`` …)."""
    builder = registry.preset(preset).builder
    if callable(builder):
        return importlib.import_module(builder.__module__)
    return importlib.import_module(str(builder).partition(":")[0])


def origin(preset: str, values: dict, options=()) -> Origin:
    """The :class:`Origin` of a vehicle built from ``values`` (float ones become array leaves)."""
    nums = {k: jnp.asarray(v, dtype=float) for k, v in values.items() if is_number(v)}
    static = tuple((k, v) for k, v in values.items() if not is_number(v)) + tuple(options)
    return Origin(preset=preset, values=nums, static=static)


def unsteady_variant(vehicle, unsteady):
    """``vehicle`` with the unsteady strip model (:func:`flapjax.aero.unsteady.with_unsteady`),
    the choice kept in its origin so that whoever rebuilds it builds the same model."""
    from flapjax.aero.unsteady import with_unsteady

    v = with_unsteady(vehicle, unsteady)
    return dataclasses.replace(v, origin=dataclasses.replace(
        v.origin, static=v.origin.static + (("unsteady", unsteady),)))


def _origin_of(vehicle_or_name) -> tuple[str, dict, tuple]:
    if isinstance(vehicle_or_name, str):
        defaults = dict(module(vehicle_or_name).DEFAULTS)
        return vehicle_or_name, defaults, ()
    o = getattr(vehicle_or_name, "origin", None)
    if o is None:
        name = getattr(vehicle_or_name, "name", type(vehicle_or_name).__name__)
        raise ValueError(f"{name} was not built by a preset (it carries no origin), so it has "
                         f"no preset parameters; build it with flapjax.vehicle(name, **overrides)")
    values = {k: v for k, v in o.static}
    values.update({k: (float(v) if np.ndim(v) == 0 else np.asarray(v))
                   for k, v in o.values.items()})
    return o.preset, values, o.static


def parameters(vehicle_or_name) -> dict[str, Parameter]:
    """The overridable physical parameters of a preset vehicle, by name, with the values it
    was built with, their units and provenance (:class:`Parameter`).

    ``vehicle_or_name``: a vehicle built by ``flapjax.vehicle(name, **overrides)`` (or
    by a batch of its preset's builder), or a preset name (the defaults).
    """
    preset, values, _ = _origin_of(vehicle_or_name)
    mod = module(preset)
    table = getattr(mod, "PARAMETERS", {})
    out = {}
    for name, default in mod.DEFAULTS.items():
        unit, provenance, source = table.get(name, ("", "chosen", "not documented"))
        out[name] = Parameter(name, values.get(name, default), unit, provenance, source, default)
    return out


def traceable(preset: str) -> bool:
    """Whether preset ``preset`` has a traceable ``build`` (and a vectorised ``check``)."""
    mod = module(preset)
    return callable(getattr(mod, "build", None)) and callable(getattr(mod, "check", None))


def builder(vehicle):
    """``values → Vehicle`` rebuilding ``vehicle``'s preset with its structure (traceable), and
    the vehicle's own parameter values; ``ValueError`` for a preset without a traceable build."""
    preset, values, static = _origin_of(vehicle)
    if not traceable(preset):
        raise ValueError(f"preset {preset!r} has no traceable builder (its parameters reach "
                         "analyses only through concrete rebuilds)")
    mod = module(preset)
    options = {k: v for k, v in static if k not in mod.DEFAULTS}
    base = {k: v for k, v in values.items() if k in mod.DEFAULTS}
    return PresetBuild(preset, base, options), base


def _key(x):
    """A hashable stand-in for a parameter or option value: arrays by shape and elements,
    an unhashable object by identity."""
    if isinstance(x, np.ndarray | jax.Array):
        a = np.asarray(x)
        return ("array", a.shape, tuple(a.ravel().tolist()))
    if isinstance(x, tuple | list):
        return (type(x).__name__, tuple(_key(e) for e in x))
    try:
        hash(x)
    except TypeError:
        return ("id", id(x))
    return x


class PresetBuild:
    """``new values → Vehicle``: the preset's traceable ``build`` with ``base`` (every
    parameter's value) updated by ``new``, structure fixed by ``options``.

    Equal, and equally hashed, when preset, values and options are equal, so a jitted
    function that holds it as a static field (:func:`flapjax.identify`'s model, the
    gradients of :mod:`flapjax.study.gradients`) compiles once for two rebuilds of equal
    vehicles rather than once per call.
    """

    __slots__ = ("preset", "base", "options", "_hash_key")

    def __init__(self, preset: str, base: dict, options: dict):
        self.preset, self.base, self.options = preset, dict(base), dict(options)
        self._hash_key = (preset, tuple(sorted((k, _key(v)) for k, v in self.base.items())),
                          tuple(sorted((k, _key(v)) for k, v in self.options.items())))

    def __call__(self, new: dict):
        return module(self.preset).build({**self.base, **new}, **self.options)

    def __eq__(self, other):
        return isinstance(other, PresetBuild) and self._hash_key == other._hash_key

    def __hash__(self):
        return hash(self._hash_key)

    def __repr__(self):
        return f"PresetBuild({self.preset!r})"


def leaf_builder(vehicle, select):
    """``(build, base, names, units)`` for a selector ``vehicle -> leaf`` or ``-> (leaf, …)`` of
    array leaves (``free`` of :func:`flapjax.identify`): every element of each selected leaf is one unknown,
    named ``leaf{k}`` (a scalar) or ``leaf{k}[j]`` (the ``j``-th element, flat order), and
    the vehicle's other leaves stay as they are (no preset rebuild)."""
    picked = select(vehicle)
    single = not isinstance(picked, tuple | list)
    leaves = (picked,) if single else tuple(picked)
    if not leaves:
        raise ValueError("free: the selector returned no leaves")
    shapes, names, base = [], [], {}
    for k, leaf in enumerate(leaves):
        if not isinstance(leaf, jax.Array | np.ndarray | float) or isinstance(leaf, bool):
            raise ValueError(f"free: the selector's leaf {k} is {type(leaf).__name__}, not an "
                             "array of numbers")
        a = np.asarray(leaf, dtype=float)
        shapes.append(a.shape)
        for j, v in enumerate(a.reshape(-1)):
            name = f"leaf{k}" if a.ndim == 0 else f"leaf{k}[{j}]"
            names.append(name)
            base[name] = float(v)

    def build(values: dict):
        new, i = [], 0
        for shape in shapes:
            size = int(np.prod(shape))
            flat = jnp.stack([jnp.asarray(values[names[i + j]], float) for j in range(size)])
            new.append(flat.reshape(shape))
            i += size
        return eqx.tree_at(select, vehicle, new[0] if single else type(picked)(new))

    return build, base, tuple(names), {n: "" for n in names}


def first_bad(value, ok):
    """``None`` if ``ok(value)`` holds everywhere, else the first offending value (as given
    for a scalar, a float for an array's element)."""
    a = np.asarray(value, dtype=float)
    good = np.asarray(ok(a), dtype=bool)
    if np.all(good):
        return None
    if a.ndim == 0:
        return value
    return float(a.reshape(-1)[np.flatnonzero(~np.broadcast_to(good, a.shape).reshape(-1))[0]])


def float_arrays(p: dict) -> dict:
    """``p`` with every float parameter as a float64 array (a builder's traced leaves)."""
    return {k: (as_array(v) if is_number(v) else v) for k, v in p.items()}


def unscaled(p: dict) -> bool:
    """Whether ``p``'s coefficient scales ``lift_scale`` and ``drag_scale`` are both concrete
    and exactly 1 (the published fit, unwrapped); a traced scale is kept as a factor."""
    return all(concrete(p[k]) and float(p[k]) == 1.0 for k in ("lift_scale", "drag_scale"))


def array_module(p: dict):
    """``jax.numpy`` for a parameter dict with a traced number, else NumPy
    (:func:`flapjax.geometry.mass.xp` of its float parameters)."""
    return xp(*[v for v in p.values() if is_number(v)])


def with_defaults(defaults: dict, overrides: dict, what: str) -> dict:
    """``defaults`` updated by ``overrides``; ``ValueError`` naming any unknown key."""
    unknown = sorted(set(overrides) - set(defaults))
    if unknown:
        raise ValueError(f"unknown {what} parameter(s) {unknown}; valid: {', '.join(defaults)}")
    return {**defaults, **overrides}


def require(preset: str, p: dict, keys, ok, what: str, unit: str = "") -> None:
    """``ValueError`` "``preset``: KEY must ``what``, got VALUE" for the first of ``keys``
    whose value (scalar or array, NumPy) fails ``ok``; ``unit`` follows the value."""
    for key in keys:
        bad = first_bad(p[key], ok)
        if bad is not None:
            raise ValueError(f"{preset}: {key} must {what}, got {bad!r}{unit}")


def positive(x):
    return np.isfinite(x) & (x > 0)


def require_mass_above_wings(preset: str, p: dict) -> None:
    """The body ``mass`` must exceed the two wings' ``2 wing_mass`` (kg; scalars or arrays)."""
    m, w = np.broadcast_arrays(np.asarray(p["mass"], float), 2 * np.asarray(p["wing_mass"], float))
    if np.any(m <= w):
        k = np.flatnonzero((m <= w).reshape(-1))[0]
        mass = p["mass"] if m.ndim == 0 else float(m.reshape(-1)[k])
        raise ValueError(f"{preset}: mass {mass!r} kg must exceed the two wings' "
                         f"{float(w.reshape(-1)[k]):.6g} kg")


def build_compiled(build, p: dict, n_strips: int, structural=(), options=()):
    """``build(p, n_strips)`` of a traceable preset, run as one compiled program.

    Run op by op, a builder dispatches a hundred small JAX operations, each compiled
    the first time it is met (seconds in all).  Compiled as one program, whose float
    parameters are traced (any values share it) and which the persistent
    compilation cache keeps, it builds in milliseconds.  ``p`` must have been
    checked (NumPy) before: inside ``build`` the checks see tracers and are skipped.
    ``structural``: scalar parameters whose concrete value the builder reads to choose
    the vehicle's structure (the hawkmoth's coefficient scales, unwrapped at exactly 1);
    they stay concrete, so the vehicle is the one the builder gives op by op.
    ``options``: ``(name, value)`` pairs of further static keyword arguments of ``build``.
    """
    keys = tuple(p)
    fixed = {k: float(np.asarray(p[k])) for k in structural if np.size(p[k]) == 1}
    nums = {k: np.asarray(v, dtype=float) for k, v in p.items()
            if is_number(v) and k not in fixed}
    rest = tuple((k, fixed.get(k, v)) for k, v in p.items() if not is_number(v) or k in fixed)
    return _build_program(build, keys, nums, rest, int(n_strips), tuple(options))


@eqx.filter_jit
def _build_program(build, keys, nums, rest, n_strips, options):
    values = {**nums, **dict(rest)}
    return build({k: values[k] for k in keys}, n_strips=n_strips, **dict(options))
