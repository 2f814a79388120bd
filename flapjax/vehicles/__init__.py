"""Vehicle presets: one module each, ``flapjax.vehicles.<name>.vehicle(**overrides)``."""

from __future__ import annotations

import importlib

_PRESETS = ("hawkmoth", "samara")


def names() -> tuple[str, ...]:
    """Names of the available presets."""
    return _PRESETS


def get(name: str, **overrides):
    """Build preset ``name`` with keyword overrides of its physical parameters."""
    if name not in _PRESETS:
        raise ValueError(f"unknown vehicle {name!r}; valid vehicles: {', '.join(_PRESETS)}")
    module = importlib.import_module(f"flapjax.vehicles.{name}")
    return module.vehicle(**overrides)
