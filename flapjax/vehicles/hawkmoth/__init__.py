"""Hawkmoth *Manduca sexta* (Kim & Han): the preset and its passive-pitch variant.

:func:`vehicle` builds the rigid-wing preset (parameters with provenance in
:mod:`flapjax.vehicles.hawkmoth.preset`), :func:`passive_pitch_vehicle` the
same moth with wings feathering on a torsional hinge.
"""

from __future__ import annotations

from flapjax.vehicles.hawkmoth.preset import (
    BODY_AXES,
    DEFAULTS,
    SECTIONS,
    TITLE,
    TRIM_FREE,
    body_parts,
    passive_pitch_vehicle,
    vehicle,
)
from flapjax.vehicles.registry import Preset, register

PRESET = register(Preset(name="hawkmoth", builder=vehicle, title=TITLE, sections=SECTIONS))

__all__ = ["BODY_AXES", "DEFAULTS", "PRESET", "SECTIONS", "TITLE", "TRIM_FREE", "body_parts",
           "passive_pitch_vehicle", "vehicle"]
