"""The preset registry: what the library and the command line know about each named vehicle.

A preset package registers one :class:`Preset` when it is imported
(:mod:`flapjax.vehicles` imports the built-in ones).  Analyses never look a
preset up: they read what they need from the vehicle itself
(:class:`~flapjax.metadata.VehicleInfo` on ``vehicle.info``).  The command
line reads the registry for the list of vehicles and for the commands a
preset adds (:attr:`Preset.cli`).
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable, Mapping


@dataclasses.dataclass(frozen=True)
class Preset:
    """A named vehicle preset.

    ``builder(**overrides)`` returns the :class:`~flapjax.vehicle.Vehicle`; it
    may also be given as ``"package.module:function"``, imported on the first
    :meth:`build`, so that registering a preset (and listing the presets with
    ``flapjax vehicles``) costs no import of JAX or of the preset's modules;
    ``title`` is the one-line description ``flapjax vehicles`` lists;
    ``sections`` the report/CLI sections that apply (as the built vehicle's
    ``info.sections``); ``reference``: a published operating point, input name
    → SI value, where the source gives one; ``cli``: the module (dotted path)
    of the preset's command-line section, or ``None``.  That module defines
    ``register(subparsers)`` for commands of its own and may define
    ``HANDLERS``, a mapping from a generic command's name (``"simulate"``) to the
    function that serves it for this vehicle.  It is imported by the command
    line only, so a preset's package never depends on the CLI.
    """

    name: str
    builder: Callable[..., object] | str
    title: str
    sections: tuple[str, ...] = ()
    reference: Mapping[str, float] | None = None
    cli: str | None = None

    def build(self, **overrides):
        return resolve(self.builder)(**overrides)


def resolve(target):
    """``target`` itself if callable, else the object a ``"module:attribute"`` string names."""
    if callable(target):
        return target
    module, sep, attr = str(target).partition(":")
    if not sep or not module or not attr:
        raise ValueError(f"a builder is a callable or 'module:function', got {target!r}")
    return getattr(importlib.import_module(module), attr)


_PRESETS: dict[str, Preset] = {}


def register(preset: Preset) -> Preset:
    """Add ``preset`` under its name (a second registration of a name replaces the first)."""
    if not isinstance(preset, Preset):
        raise TypeError(f"register takes a Preset, got {type(preset).__name__}")
    if not callable(preset.builder) and ":" not in str(preset.builder):
        raise ValueError(f"preset {preset.name!r}: builder must be a callable or "
                         f"'module:function', got {preset.builder!r}")
    if not preset.name or not isinstance(preset.name, str):
        raise ValueError(f"a preset needs a non-empty name, got {preset.name!r}")
    _PRESETS[preset.name] = preset
    return preset


def names() -> tuple[str, ...]:
    """Names of the registered presets, in registration order."""
    return tuple(_PRESETS)


def presets() -> tuple[Preset, ...]:
    """The registered presets, in registration order."""
    return tuple(_PRESETS.values())


def preset(name: str) -> Preset:
    """The registry entry of ``name``; ``ValueError`` listing the valid names otherwise."""
    try:
        return _PRESETS[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown vehicle {name!r}; valid vehicles: {', '.join(_PRESETS)}"
        ) from None


def from_args(args):
    """The preset a command's arguments name: ``args.vehicle``, with ``args.strips`` strips
    per wing where given (``None`` or absent: the preset's default)."""
    strips = getattr(args, "strips", None)
    return get(args.vehicle, **({} if strips is None else {"n_strips": strips}))


def get(name: str, **overrides):
    """Build preset ``name`` with keyword overrides of its physical parameters."""
    return preset(name).build(**overrides)


def provenance(vehicle) -> tuple[str, dict] | None:
    """``(preset name, overrides)`` that ``vehicle`` was built from (its ``origin``), or ``None``.

    A preset records them on the vehicle it builds (:class:`~flapjax.metadata.Origin`); a
    vehicle changed afterwards (``eqx.tree_at``, ``replace``) keeps them, so whoever
    rebuilds from them compares the result with the vehicle.
    """
    o = getattr(vehicle, "origin", None)
    if o is None:
        return None
    defaults = getattr(importlib.import_module(_module_of(preset(o.preset).builder)), "DEFAULTS",
                       {})
    values = {**dict(o.static), **{k: float(v) for k, v in o.values.items()}}
    return o.preset, {k: v for k, v in values.items()
                      if k in defaults and not _same(v, defaults[k])}


def _module_of(builder) -> str:
    return builder.__module__ if callable(builder) else str(builder).partition(":")[0]


def _same(a, b) -> bool:
    try:
        return bool(a == b) or (float(a) == float(b))
    except (TypeError, ValueError):
        return False
