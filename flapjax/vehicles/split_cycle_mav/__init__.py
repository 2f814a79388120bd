"""Split-cycle flapping MAV (Nogar et al., after Doman et al.): the preset.

:func:`vehicle` builds it with ``model="simple"`` (``L = k_L φ̇²``,
``D = k_D φ̇²``, no inertia) or ``model="blade_element"``; parameters with
provenance in :mod:`flapjax.vehicles.split_cycle_mav.preset`.  Registering the
preset imports nothing heavy: the builder is named by its module path and the
names below load :mod:`~.preset` on first use.
"""

from __future__ import annotations

import importlib

from flapjax.vehicles.registry import Preset, register

TITLE = 'Split-cycle flapping MAV (Nogar et al., after Doman et al.): two independently driven wings.'
SECTIONS = ("effectiveness", "sweep", "trim")

PRESET = register(Preset(name="split_cycle_mav",
                         builder="flapjax.vehicles.split_cycle_mav.preset:vehicle",
                         title=TITLE, sections=SECTIONS,
                         cli="flapjax.vehicles.split_cycle_mav.cli"))

_LAZY = ("DEFAULTS", "INPUTS", "MODELS", "R_BP", "hover_omega", "omega_estimate",
         "simple_coefficients", "vehicle")
_LOOP = ("saturation_study", "evaluation_cases", "fly", "measures", "model_for", "hover_multipliers",
         "periodic_start")
_FLEX = ("flexible_vehicle", "flexibility_study")

__all__ = ["PRESET", "SECTIONS", "TITLE", *_LAZY, *_LOOP, *_FLEX]


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module("flapjax.vehicles.split_cycle_mav.preset"), name)
    if name in _LOOP:
        return getattr(importlib.import_module("flapjax.vehicles.split_cycle_mav.closed_loop"), name)
    if name in _FLEX:
        return getattr(importlib.import_module("flapjax.vehicles.split_cycle_mav.flexible"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
