"""Hawkmoth *Manduca sexta* (Kim & Han): the preset and its passive-pitch variant.

:func:`vehicle` builds the rigid-wing preset (parameters with provenance in
:mod:`flapjax.vehicles.hawkmoth.preset`), :func:`passive_pitch_vehicle` the
same moth with wings feathering on a torsional hinge.

Registering the preset imports nothing heavy: the builder is named by its
module path and the public names below load :mod:`~.preset` on first use, so
``flapjax vehicles`` lists the moth without importing JAX.  ``TITLE`` and
``SECTIONS`` here are checked against the built vehicle's ``info`` by the tests.
"""

from __future__ import annotations

import importlib

from flapjax.vehicles.registry import Preset, register

TITLE = "Hawkmoth *Manduca sexta* (Kim & Han, control effectiveness by a multibody model)."
SECTIONS = ("effectiveness", "sweep", "trim", "linearize", "simulate", "floquet")

PRESET = register(Preset(name="hawkmoth", builder="flapjax.vehicles.hawkmoth.preset:vehicle",
                         title=TITLE, sections=SECTIONS))

_LAZY = ("BODY_AXES", "DEFAULTS", "TRIM_FREE", "body_parts", "passive_pitch_vehicle", "vehicle")

__all__ = ["PRESET", "SECTIONS", "TITLE", *_LAZY]


def __getattr__(name):
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module("flapjax.vehicles.hawkmoth.preset"), name)
