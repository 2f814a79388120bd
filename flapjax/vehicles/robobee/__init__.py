"""RoboBee (Harvard): the preset, stroke saturation, and its flight controller.

:func:`vehicle` builds the preset (parameters with provenance in
:mod:`flapjax.vehicles.robobee.preset`).
"""

from __future__ import annotations

from flapjax.vehicles.registry import Preset, register
from flapjax.vehicles.robobee.controller import cascaded_controller
from flapjax.vehicles.robobee.preset import (
    BODY_AXES,
    DEFAULTS,
    INPUTS,
    SECTIONS,
    TITLE,
    stroke_peak,
    vehicle,
)

PRESET = register(Preset(name="robobee", builder=vehicle, title=TITLE, sections=SECTIONS,
                         cli="flapjax.vehicles.robobee.cli"))

__all__ = ["BODY_AXES", "DEFAULTS", "INPUTS", "PRESET", "SECTIONS", "TITLE", "cascaded_controller",
           "stroke_peak", "vehicle"]
