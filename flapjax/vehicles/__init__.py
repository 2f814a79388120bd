"""Vehicle presets, one package each, found by name through :mod:`flapjax.vehicles.registry`.

``flapjax.vehicles.get(name, **overrides)`` (also ``flapjax.vehicle``) builds a
registered preset; importing this package registers the built-in ones
(:mod:`~flapjax.vehicles.bat`, :mod:`~flapjax.vehicles.hawkmoth`, :mod:`~flapjax.vehicles.robobee`,
:mod:`~flapjax.vehicles.samara`, :mod:`~flapjax.vehicles.split_cycle_mav`).
"""

from __future__ import annotations

from flapjax.vehicles import bat, hawkmoth, robobee, samara, split_cycle_mav
from flapjax.vehicles.registry import Preset, get, names, preset, presets, register

__all__ = ["Preset", "bat", "get", "hawkmoth", "names", "preset", "presets", "register", "robobee",
           "samara", "split_cycle_mav"]
