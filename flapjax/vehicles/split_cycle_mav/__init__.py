"""Split-cycle flapping MAV (Nogar et al., after Doman et al.): the preset.

:func:`vehicle` builds it with ``model="simple"`` (``L = k_L φ̇²``,
``D = k_D φ̇²``, no inertia) or ``model="blade_element"``; parameters with
provenance in :mod:`flapjax.vehicles.split_cycle_mav.preset`.
"""

from __future__ import annotations

from flapjax.vehicles.registry import Preset, register
from flapjax.vehicles.split_cycle_mav.preset import (
    DEFAULTS,
    INPUTS,
    MODELS,
    R_BP,
    SECTIONS,
    TITLE,
    hover_omega,
    omega_estimate,
    simple_coefficients,
    vehicle,
)

PRESET = register(Preset(name="split_cycle_mav", builder=vehicle, title=TITLE, sections=SECTIONS))

__all__ = ["DEFAULTS", "INPUTS", "MODELS", "PRESET", "R_BP", "SECTIONS", "TITLE", "hover_omega",
           "omega_estimate", "simple_coefficients", "vehicle"]
