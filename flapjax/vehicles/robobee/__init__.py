"""RoboBee (Harvard): the preset, stroke saturation, its flight controller and forced response.

Modules: :mod:`~flapjax.vehicles.robobee.preset` (parameters with provenance,
:func:`vehicle`, :func:`stroke_peak`), :mod:`~flapjax.vehicles.robobee.controller`
(:func:`cascaded_controller`), :mod:`~flapjax.vehicles.robobee.response`
(:func:`forced_response`), :mod:`~flapjax.vehicles.robobee.flight` (flight
summaries and figure) and :mod:`~flapjax.vehicles.robobee.cli` (the command-line
section, loaded by the command line only).  Registering the preset imports
nothing heavy: the builder is named by its module path and the names below load
their modules on first use.
"""

from __future__ import annotations

import importlib

from flapjax.vehicles.registry import Preset, register

TITLE = "RoboBee (Harvard): piezo stroke actuators, passive wing pitch"
SECTIONS = ("effectiveness", "sweep", "trim", "linearize", "simulate")

PRESET = register(Preset(name="robobee", builder="flapjax.vehicles.robobee.preset:vehicle",
                         title=TITLE, sections=SECTIONS, cli="flapjax.vehicles.robobee.cli"))

#: public name → the submodule that defines it
_LAZY = {
    **{n: "flapjax.vehicles.robobee.preset"
       for n in ("BODY_AXES", "DEFAULTS", "INPUTS", "stroke_peak", "vehicle")},
    **{n: "flapjax.vehicles.robobee.controller" for n in ("cascaded_controller", "settling_time")},
    "forced_response": "flapjax.vehicles.robobee.response",
}

__all__ = ["PRESET", "SECTIONS", "TITLE", *_LAZY]


def __getattr__(name):
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(_LAZY[name]), name)
